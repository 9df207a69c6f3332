# One command each; every target sets up a fresh clone first (venv, ROS, colcon build).
SHELL := /bin/bash
ENV := source scripts/env.sh
PYTEST_ARGS ?=

.PHONY: setup demo test lint bench clean

setup:
	bash scripts/setup.sh

demo: setup
	$(ENV) && python -m gbc_tools.demo

test: setup
	$(ENV) && ruff check . && python -m pytest -q $(PYTEST_ARGS)

lint: setup
	$(ENV) && ruff check .

bench: setup
	$(ENV) && python bench/run.py $(BENCH_ARGS)

clean:
	rm -rf build install log build.log
