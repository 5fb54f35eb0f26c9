# climb: `make demo` runs the paper's experiment, `make test` the test suite.
# Both create the virtual environment and install everything first (idempotent).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
CLIMB  := $(VENV)/bin/climb

.PHONY: install demo lint test test-fast bench bench-end-rules clean

install: $(VENV)/.installed

# setup.py builds record/ode_step.c (the ODE world's step) and record/msgjson.c (the step messages) into the package: rebuilt when they change.
$(VENV)/.installed: pyproject.toml setup.py record/ode_step.c record/msgjson.c record/shortest.cpp
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test,ray]"
	touch $@

demo: install
	$(CLIMB) paper --out data/paper

# Lint and type checks first (pyproject.toml: [tool.ruff], [tool.mypy]); any failure stops.
lint: install
	$(PY) -m ruff check
	$(PY) tools/typecheck.py

test: lint
	$(PY) -m pytest -q

test-fast: lint
	$(PY) -m pytest -q -m "not slow and not browser"

# Every benchmark (docs/benchmarks.md: what each measures, its last figures and the
# machine's load). Long: most of it is the end rules' validation set (1500 trials
# recorded without the heuristic rule) and throughput_bench's baseline build and runs.
# Nothing here is asserted by `make test`.
bench: install
	$(PY) benchmarks/throughput_bench.py --per-engine
	$(PY) benchmarks/record_bench.py --engine pybullet mujoco ode --repeat 3
	$(PY) benchmarks/record_profile.py --cpu
	$(PY) benchmarks/record_profile.py --cpu --engine mujoco
	$(PY) benchmarks/engine_bench.py --repeat 1
	$(PY) benchmarks/sweep_bench.py --trials 8 --engine pybullet mujoco ode --paper
	$(PY) benchmarks/analyze_bench.py
	$(PY) benchmarks/replay_bench.py
	$(PY) benchmarks/sequential_bench.py
	$(PY) benchmarks/env_bench.py --engine pybullet mujoco ode
	$(MAKE) bench-end-rules

# The heuristic end rule's validation (record/scene.py; docs/benchmarks.md): the tuning
# worlds recorded to their natural end without it, then cut where it fires offline.
bench-end-rules: install
	$(CLIMB) sweep data/experiments/end-rules.toml --out data/bench/end-rules --set stop_rules= --workers 2
	$(PY) benchmarks/end_rules.py data/bench/end-rules/runs --list

clean:
	rm -rf $(VENV) .pytest_cache
