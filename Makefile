# Two commands (see README): `make run` runs the paper's spreader scenario, `make test` the tests.
VENV ?= .venv
OUT ?= out
# `make run` is the fast first look (~2 min); `make run RUN_ARGS=` the full-resolution chain (~3.5 min, half of it the CFD)
RUN_ARGS ?= --fast
PYTEST_ARGS ?=

.PHONY: setup run lint test test-quick bench clean

LINTED = src tests benchmarks scripts examples

setup:
	bash scripts/setup.sh

run: setup
	$(VENV)/bin/spreadsim run paper -o $(OUT) $(RUN_ARGS)

# the layering contracts (docs/architecture.md), ruff's rules and its formatting
lint: setup
	$(VENV)/bin/lint-imports --no-cache
	$(VENV)/bin/ruff check $(LINTED)
	$(VENV)/bin/ruff format --check $(LINTED)

test: setup lint
	$(VENV)/bin/python -m pytest -n 2 --durations=15 $(PYTEST_ARGS)

# the daily subset: the unit and physics tests that run in seconds (not slow, not heavy)
test-quick: setup
	$(VENV)/bin/python -m pytest -n 2 -m quick $(PYTEST_ARGS)

bench: setup
	$(VENV)/bin/python benchmarks/bench_models.py

clean:
	rm -rf $(OUT) .pytest_cache
