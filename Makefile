# climb: `make demo` runs the paper's experiment, `make test` the test suite.
# Both create the virtual environment and install everything first (idempotent).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
CLIMB  := $(VENV)/bin/climb

.PHONY: install demo test test-fast bench clean

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test,ray]"
	touch $@

demo: install
	$(CLIMB) record --strategy baseline --y0 -0.1425 --seed 0 --out data/runs
	$(CLIMB) record --strategy fa --y0 -0.1425 --seed 0 --out data/runs

test: install
	$(PY) -m pytest -q

test-fast: install
	$(PY) -m pytest -q -m "not slow and not browser"

bench: install
	$(PY) benchmarks/record_bench.py
	$(PY) benchmarks/analyze_bench.py
	$(PY) benchmarks/replay_bench.py

clean:
	rm -rf $(VENV) .pytest_cache
