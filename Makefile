# Targets the README and CI call. PYTHON is the interpreter of the environment to use.
PYTHON ?= $(if $(wildcard .venv/bin/python),.venv/bin/python,python3)
SCALE ?= paper
OUT ?= outputs/paper
LAUNCHER ?= pool
# Worker processes of the reproduction's local pool (LAUNCHER=ray: Ray's own).
JOBS ?= 2
ARGS ?=
# pytest-xdist processes for the default suite (`auto`: one per core); files stay whole on one
# process (--dist loadfile), so a module's fixtures are built once.
TEST_WORKERS ?= 2

.PHONY: install test test-slow test-lowest lint format bench reproduce-paper reproduce-study

install:  ## install shiv and its development tools into the current environment
	$(PYTHON) -m pip install -e ".[dev]"

test:  ## the default test suite (slow tests excluded), on $(TEST_WORKERS) processes
	$(PYTHON) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

test-slow:  ## the long tests only
	$(PYTHON) -m pytest -q -m slow

test-lowest:  ## the default suite on the lowest dependency releases pyproject.toml declares (.venv-lowest)
	python3 -m venv .venv-lowest
	.venv-lowest/bin/python -m pip install --quiet --upgrade pip
	.venv-lowest/bin/python .ci/lowest_pins.py > .venv-lowest/constraints.txt
	.venv-lowest/bin/pip install --quiet -c .venv-lowest/constraints.txt -e ".[dev]"
	.venv-lowest/bin/pip list --format=freeze | grep -iE '^(numpy|scikit-learn|scipy|pandas|matplotlib|hydra-core|omegaconf|gymnasium|pymunk|opencv-python-headless)=='
	.venv-lowest/bin/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

lint:  ## ruff lint and format check
	$(PYTHON) -m ruff check .
	$(PYTHON) -m ruff format --check .

format:
	$(PYTHON) -m ruff format .
	$(PYTHON) -m ruff check --fix .

# The speed benchmarks of benchmarks/ at their default sizes (the
# accuracy of approximate kernels, bench_policy's LinearSVC fits and the reproduction's
# projection take longer, or an output to read: run them by hand, each names its command).
bench:  ## speed benchmarks (print their figures; minutes)
	$(PYTHON) benchmarks/bench_driving_frame.py
	$(PYTHON) benchmarks/bench_controller.py
	$(PYTHON) benchmarks/bench_refit.py
	$(PYTHON) benchmarks/bench_selectors.py --driving
	$(PYTHON) benchmarks/bench_driving_iteration.py
	$(PYTHON) benchmarks/bench_checkpoint_interval.py
	$(PYTHON) benchmarks/bench_scaling.py
	$(PYTHON) benchmarks/bench_exact_speedups.py

reproduce-paper:  ## the paper's artifacts into $(OUT) (SCALE=quick: minutes); re-run to resume
	$(PYTHON) -m shiv.experiments.reproduce --scope paper --scale $(SCALE) --out $(OUT) --launcher $(LAUNCHER) --jobs $(JOBS) $(ARGS)

reproduce-study:  ## the paper's artifacts, the equal-budget curves and the ablations into $(OUT); reuses reproduce-paper's runs
	$(PYTHON) -m shiv.experiments.reproduce --scope study --scale $(SCALE) --out $(OUT) --launcher $(LAUNCHER) --jobs $(JOBS) $(ARGS)
