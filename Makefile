# The README's two commands: `make demo` (set up, run the main job) and `make test` (set up, run the tests).
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
OUT    ?= out

.PHONY: setup demo test lint test-all validate bench studio wheel check-wheel docs clean

$(VENV)/.installed: pyproject.toml package.json
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade --quiet pip
	$(PY) -m pip install --quiet -e '.[test]'
	npm ci --no-audit --no-fund --silent
	touch $@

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

# sdist and wheel in dist/; the wheel carries three.js (copied from node_modules by setup.py's build step)
wheel: setup
	$(PY) -m build --outdir dist .

# build the wheel, install it into a fresh venv outside the checkout, run the demo and the studio from there
check-wheel: setup
	$(PY) .ci/check_wheel.py

# the documentation site (Sphinx, warnings are errors) in docs/_build/html/index.html
$(VENV)/.docs-installed: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[test,docs]'
	touch $@

docs: $(VENV)/.docs-installed
	$(PY) -m sphinx -W --keep-going -b html docs docs/_build/html

clean:
	rm -rf $(VENV) node_modules $(OUT) validation/scratch dist docs/_build docs/api/generated docs/gallery
