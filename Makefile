# Two entry points: `make demo` and `make test`. Both create .venv and install
# quadnav with its test extras. torch is pinned to 2.13.0, the CPU build this
# machine keeps on disk: an unpinned torch would pull a multi-GB CUDA build.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
DEMO_DIR ?= runs/demo

.PHONY: install test lint demo bench clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[test,ray]'
	touch $@

install: $(BIN)/.installed

lint: install
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

test: lint
	$(BIN)/pytest -n 2 --durations=15

demo: install
	$(BIN)/quadnav world new --kind fixed -o $(DEMO_DIR)/paper.json
	$(BIN)/quadnav plan $(DEMO_DIR)/paper.json --planner astar -o $(DEMO_DIR)/paper_astar.json
	@echo "demo figures in $(DEMO_DIR)/"

bench: install
	$(BIN)/python benchmarks/bench_planners.py

clean:
	rm -rf $(VENV) runs
