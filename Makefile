# The README's two commands: `make demo` (set up, run the main job) and `make test` (set up, run the tests).
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
OUT    ?= out
# Everything setup installs comes at the exact versions of constraints/pyX.Y.txt for this Python (written by
# constraints/lock.sh), build tools included, so a fresh machine tomorrow gives today's verdict.
PYVER       := $(shell $(PYTHON) -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)
CONSTRAINTS ?= constraints/py$(PYVER).txt
PIP_PINNED   = $(PY) -m pip install --quiet -c $(CONSTRAINTS) --build-constraint $(CONSTRAINTS)

.PHONY: setup demo test lint test-all validate bench studio wheel check-wheel docs clean lock blender-addon library

$(VENV)/.installed: pyproject.toml package.json package-lock.json $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -c $(CONSTRAINTS) pip
	$(PIP_PINNED) -e '.[test,nir-consumers]'
	npm ci --no-audit --no-fund --silent
	touch $@

constraints/py%.txt:
	@echo "make: no pinned toolchain for Python $* ($@); snnctl's is for Python 3.11-3.13: give" \
	      "PYTHON=python3.11 (or 3.12, 3.13), or write one with constraints/lock.sh" >&2; exit 2

# re-resolve the pinned toolchain for the Pythons given (a bump: commit the result on its own)
lock:
	constraints/lock.sh $(or $(LOCK_PYTHONS),$(PYTHON))

setup: $(VENV)/.installed

demo: setup
	$(PY) -m snnctl demo --out $(OUT)

# the linter and the type checker (zero findings), then the default test suite
test: setup lint
	$(PY) -m pytest -q -n 2 -m "not slow"

lint: setup
	$(PY) -m ruff check snnctl tests validation examples
	$(PY) -m mypy

test-all: setup
	$(PY) -m pytest -q -n 2

validate: setup
	$(PY) validation/run_all.py --out validation/out

bench: setup
	$(PY) validation/bench_simulators.py --out validation/out

studio: setup
	$(PY) -m snnctl studio

# fit the controller library again on the bundled clips (snnctl/search/library.json, the shipped one; ~1.5 min)
library: setup
	$(PY) -m snnctl.search.library --workers $(or $(WORKERS),2)

# sdist and wheel in dist/; the wheel carries three.js (copied from node_modules by setup.py's build step)
wheel: setup
	PIP_CONSTRAINT=$(CURDIR)/$(CONSTRAINTS) $(PY) -m build --outdir dist .

# build the wheel, install it into a fresh venv outside the checkout, run the demo and the studio from there
check-wheel: setup
	$(PY) .ci/check_wheel.py

# the Blender add-on as dist/snnctl_blender-VERSION.zip: a Blender 4.2+ extension that also installs as a legacy
# add-on (docs/blender.md); it needs no venv
blender-addon:
	$(PYTHON) blender/build.py --out dist

# the documentation site (Sphinx, warnings are errors) in docs/_build/html/index.html
$(VENV)/.docs-installed: $(VENV)/.installed
	$(PIP_PINNED) -e '.[test,docs,nir-consumers]'
	touch $@

docs: $(VENV)/.docs-installed
	$(PY) -m sphinx -W --keep-going -b html docs docs/_build/html

clean:
	rm -rf $(VENV) node_modules $(OUT) validation/scratch dist docs/_build docs/api/generated docs/gallery
