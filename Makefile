# The README's two commands: `make demo` (set up, run the main job) and `make test` (set up, run the tests).
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
OUT    ?= out

.PHONY: setup demo test test-all validate bench studio clean

$(VENV)/.installed: pyproject.toml package.json
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade --quiet pip
	$(PY) -m pip install --quiet -e '.[test]'
	npm ci --no-audit --no-fund --silent
	touch $@

setup: $(VENV)/.installed

demo: setup
	$(PY) -m snnctl demo --out $(OUT)

test: setup
	$(PY) -m pytest -q -n 2 -m "not slow"

test-all: setup
	$(PY) -m pytest -q -n 2

validate: setup
	$(PY) validation/run_all.py --out validation/out

bench: setup
	$(PY) validation/bench_simulators.py --out validation/out

studio: setup
	$(PY) -m snnctl studio

clean:
	rm -rf $(VENV) node_modules $(OUT) validation/out
