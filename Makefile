# Troupe monorepo tasks.  `make demo` and `make test` work on a fresh machine:
# each creates .venv, installs what it needs and runs.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
BENCH_VENV := .venv-bench
EPYMARL_VENV := .venv-epymarl
# EPyMARL, the training-speed anchor: not on PyPI, so cloned at the commit the speed table names
EPYMARL_REPO ?= https://github.com/uoe-agents/epymarl.git
EPYMARL_COMMIT ?= cbc38c0
BENCH_ARGS ?=
PIP_FLAGS := --disable-pip-version-check --quiet

.PHONY: demo envs-demo test test-fast lint format bench bench-metrics bench-training golden clean browser

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# the packages and their run-time extras
# torch first, pinned to the CPU wheel: an unpinned torch would pull a multi-GB CUDA build
$(VENV)/.installed-run: $(BIN)/python packages/envs/pyproject.toml packages/metrics/pyproject.toml packages/baselines/pyproject.toml
	$(BIN)/pip install $(PIP_FLAGS) "torch==2.13.0"
	$(BIN)/pip install $(PIP_FLAGS) -e "packages/envs[render]" -e "packages/metrics[plot]" -e packages/baselines
	touch $@

# plus the test extras and dev tools
$(VENV)/.installed-test: $(VENV)/.installed-run pyproject.toml
	$(BIN)/pip install $(PIP_FLAGS) -e "packages/envs[render,test]" -e "packages/metrics[plot,test]" \
		-e "packages/baselines[test,study,ray]" "ruff>=0.6" "pytest-xdist>=3"
	# mpe2 for the baselines' third-party-env test; --no-deps keeps its pygame-ce off (pygame is here)
	$(BIN)/pip install $(PIP_FLAGS) --no-deps "mpe2==1.1.1"
	touch $@

# the main job: train QMIX on LBF for a few minutes, then the troupe-metrics report of the run
DEMO_OUT := out/demo
demo: $(VENV)/.installed-run
	rm -rf $(DEMO_OUT)/runs
	$(BIN)/troupe-train --algo qmix --env lbf/8x8-2p-3f-v0 --timesteps 150000 --seed 0 \
		--eval-freq 15000 --eval-episodes 50 --checkpoint-freq 50000 --out $(DEMO_OUT)/runs --no-progress
	$(BIN)/troupe-metrics report $(DEMO_OUT)/runs --out $(DEMO_OUT)/report

# a tour of every benchmark task with a random policy (table, steps/s, one PNG per task)
envs-demo: $(VENV)/.installed-run
	$(BIN)/python examples/demo.py

# the headless Chromium that loads troupe-metrics' HTML report in its test (system package, needs root)
browser:
	command -v chromium >/dev/null 2>&1 || (apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium)

test: $(VENV)/.installed-test browser
	$(BIN)/python -m pytest -n 2

test-fast: $(VENV)/.installed-test
	$(BIN)/python -m pytest -n 2 -m "not slow"

lint: $(VENV)/.installed-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(VENV)/.installed-test
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

# benchmarks run in their own environment, beside the anchor packages
$(BENCH_VENV)/.installed: packages/envs/pyproject.toml
	$(PYTHON) -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/pip install $(PIP_FLAGS) -e packages/envs "lbforaging==2.0.0" "mpe2==1.1.1" "rware==2.0.0"
	touch $@

bench: $(BENCH_VENV)/.installed
	$(BENCH_VENV)/bin/python benchmarks/envs.py

bench-metrics: $(VENV)/.installed-run
	$(BIN)/python benchmarks/metrics.py

# training speed beside EPyMARL: its own venv with EPyMARL's run-time requirements (sacred needs
# pkg_resources, hence setuptools<81; lbforaging 2.0.0 has the v3 ids EPyMARL's README names) and
# troupe's packages editable, so both sides run on the same interpreter, torch and numpy
$(EPYMARL_VENV)/.installed: packages/envs/pyproject.toml packages/baselines/pyproject.toml
	$(PYTHON) -m venv $(EPYMARL_VENV)
	$(EPYMARL_VENV)/bin/pip install $(PIP_FLAGS) "torch==2.13.0"
	$(EPYMARL_VENV)/bin/pip install $(PIP_FLAGS) "setuptools<81" "sacred==0.8.7" "PyYAML>=6" "numpy>=2,<3" \
		"gymnasium==1.4.0" "cloudpickle>=3" "lbforaging==2.0.0" "rware==2.0.0" -e packages/envs -e packages/baselines
	test -f $(EPYMARL_VENV)/epymarl/src/main.py || (rm -rf $(EPYMARL_VENV)/epymarl \
		&& git clone --quiet $(EPYMARL_REPO) $(EPYMARL_VENV)/epymarl \
		&& git -C $(EPYMARL_VENV)/epymarl checkout --quiet $(EPYMARL_COMMIT))
	touch $@

bench-training: $(EPYMARL_VENV)/.installed
	$(EPYMARL_VENV)/bin/python benchmarks/training_speed.py --epymarl $(EPYMARL_VENV)/epymarl $(BENCH_ARGS)

# re-record the reference data of the anchors (lbforaging trajectories, mpe2 states)
golden: $(BENCH_VENV)/.installed
	$(BENCH_VENV)/bin/python tools/make_lbf_golden.py
	$(BENCH_VENV)/bin/python tools/make_mpe_golden.py
	$(BENCH_VENV)/bin/python tools/make_rware_golden.py

clean:
	rm -rf $(VENV) $(BENCH_VENV) $(EPYMARL_VENV) out .pytest_cache .hypothesis
