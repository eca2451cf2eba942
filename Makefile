# Two commands (see README): `make run` runs the paper's spreader scenario, `make test` the tests.
VENV ?= .venv
OUT ?= out
PYTEST_ARGS ?=

.PHONY: setup run test bench clean

setup:
	bash scripts/setup.sh

run: setup
	$(VENV)/bin/spreadsim run paper -o $(OUT)

test: setup
	$(VENV)/bin/python -m pytest -n 2 --durations=15 $(PYTEST_ARGS)

bench: setup
	$(VENV)/bin/python benchmarks/bench_models.py

clean:
	rm -rf $(OUT) .pytest_cache
