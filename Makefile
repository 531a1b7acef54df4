# endoik: every target creates the virtual environment in .venv first.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

.PHONY: setup demo site docs test fuzz lint format bench bench-peers bench-atlas bench-atlas-full bench-plan bench-tpcap bench-startup bench-local bench-scale bench-driving bench-mm clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,peers,docs]"
	touch $(STAMP)

setup: $(STAMP)

## The main jobs: the built-in scenes planned into results/plans/ (JSON and a picture
## each), and the paper reproduced into results/.
demo: $(STAMP)
	$(PY) -m endoik.apps.gallery results/plans
	$(VENV)/bin/endoik reproduce --out results

## The documentation site into site/ (strict: no broken link or reference; CI builds it).
site: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

## The site, then the long examples of its pages (the short ones run in make test).
docs: site
	ENDOIK_LONG_EXAMPLES=1 $(PY) -m pytest -q -p no:cacheprovider README.md docs

## The whole test suite (ruff first), in processes of their own: the tests in two halves,
## the mobile manipulators' tests (they load pinocchio's native libraries, which endoik
## itself runs in a child process), then the examples of the README and the docs.  Each
## process compiles thousands of XLA programs; sessions that ran all the tests in one
## process crashed inside XLA's compiler late in the run, three times in six, the cause
## not proven.
TESTS_A := $(filter-out tests/test_manipulators.py,$(wildcard tests/test_[a-m]*.py))
TESTS_B := $(wildcard tests/test_[n-z]*.py)

test: $(STAMP) lint
	$(PY) -m pytest $(TESTS_A)
	$(PY) -m pytest $(TESTS_B)
	$(PY) -m pytest tests/test_manipulators.py
	$(PY) -m pytest README.md docs

## The property tests with random seeds and 20 times their examples (for hunting bugs).
fuzz: $(STAMP)
	HYPOTHESIS_PROFILE=fuzz $(PY) -m pytest -m hypothesis

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

## Benchmarks (medians; compile time reported separately).
bench: $(STAMP)
	$(PY) benchmarks/bench_core.py

bench-peers: $(STAMP)
	$(PY) benchmarks/bench_peers.py

## Atlas throughput against plain batched solves; the 4096 x 4096 estimate.
bench-atlas: $(STAMP)
	$(PY) benchmarks/bench_atlas.py

bench-atlas-full: $(STAMP)
	$(PY) benchmarks/bench_atlas.py --full

## Constrained planning: the six scenes, perturbed starts, the parking-slot study, the peers.
bench-plan: $(STAMP)
	$(PY) benchmarks/bench_plan.py

## The planner on TPCAP parking cases and the built-in scenes, with OMPL and CasADi + IPOPT.
bench-scale: $(STAMP)
	$(PY) benchmarks/bench_scale.py

## The smoothing and the parking moves, each off and on (benchmarks/driving_results.json).
bench-driving: $(STAMP)
	$(PY) benchmarks/bench_driving.py

## Mobile manipulators: endoik against CasADi + IPOPT and a holonomic DLS (mm_results.json).
bench-mm: $(STAMP)
	$(PY) benchmarks/bench_mm.py

bench-tpcap: $(STAMP)
	$(PY) benchmarks/bench_tpcap.py

## Start-up of commands that compute nothing, and commands with the compilation cache off, cold, warm.
bench-startup: $(STAMP)
	$(PY) benchmarks/bench_startup.py

## endoik as OMPL's local planner beside OMPL's Reeds-Shepp, in the same run.
bench-local: $(STAMP)
	$(PY) benchmarks/bench_local_planner.py

clean:
	rm -rf $(VENV) results site .pytest_cache .ruff_cache
