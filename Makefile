# balance_estimation — the two commands of the README do all the set-up:
#   make demo   the main job (sets up first if needed)
#   make test   quality gates + the test suite (sets up first if needed)
SHELL := /bin/bash
VENV ?= $(CURDIR)/.venv
PY := $(VENV)/bin/python
export AMENT_PREFIX_PATH := $(VENV)
export CMAKE_PREFIX_PATH := $(VENV)
export RMW_IMPLEMENTATION ?= rmw_fastrtps_cpp
export PATH := $(VENV)/bin:$(PATH)
export MPLBACKEND ?= Agg
PYTEST_ARGS ?=

.PHONY: venv demo test lint typecheck pytest bench lock clean

venv:
	@bash tools/bootstrap.sh

demo: venv
	$(PY) -m balance_estimators.demo

lint: venv
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

typecheck: venv
	$(VENV)/bin/mypy

pytest: venv
	$(VENV)/bin/pytest $(PYTEST_ARGS)

test: venv
	@$(MAKE) --no-print-directory lint typecheck pytest

bench: venv
	@failed=""; for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || failed="$$failed $$b"; done; \
	if [ -n "$$failed" ]; then echo "benchmarks that missed their target or failed:$$failed"; exit 1; fi

# Regenerate the full lock from the current venv (run after changing requirements.txt).
lock:
	$(VENV)/bin/pip freeze --all --exclude-editable | grep -v '^-e ' | grep -viE '^(pip|balance[-_]msgs|balance[-_]estimation)==' | sort > constraints.txt

clean:
	rm -rf build install log .pytest_cache .mypy_cache .ruff_cache
