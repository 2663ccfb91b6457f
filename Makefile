# Targets the README and CI call. PYTHON is the interpreter of the environment to use.
PYTHON ?= $(if $(wildcard .venv/bin/python),.venv/bin/python,python3)
SCALE ?= paper
OUT ?= outputs/paper
LAUNCHER ?= joblib
ARGS ?=

.PHONY: install test test-slow lint format bench reproduce-paper

install:  ## install shiv and its development tools into the current environment
	$(PYTHON) -m pip install -e ".[dev]"

test:  ## the default test suite (slow tests excluded)
	$(PYTHON) -m pytest -q

test-slow:  ## the long tests only
	$(PYTHON) -m pytest -q -m slow

lint:  ## ruff lint and format check
	$(PYTHON) -m ruff check .
	$(PYTHON) -m ruff format --check .

format:
	$(PYTHON) -m ruff format .
	$(PYTHON) -m ruff check --fix .

bench:  ## speed benchmarks (print their figures; minutes)
	$(PYTHON) benchmarks/bench_selectors.py --driving
	$(PYTHON) benchmarks/bench_driving_iteration.py
	$(PYTHON) benchmarks/bench_scaling.py

reproduce-paper:  ## every figure and table into $(OUT) (SCALE=quick: minutes); re-run to resume
	$(PYTHON) -m shiv.experiments.reproduce --scale $(SCALE) --out $(OUT) --launcher $(LAUNCHER) $(ARGS)
