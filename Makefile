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

# The demo reproduces the paper on its map (2 seeds x 100 episodes of both approaches;
# the standard run with the original code's warm-up rows, which produced the paper's
# results, docs/design.md "Departures"), then flies the best learned path of each approach through RotorPy.
demo: install
	$(BIN)/quadnav reproduce --seeds 2 --jobs 2 --standard-preset original-code \
		--output-dir $(DEMO_DIR) --overwrite
	$(BIN)/quadnav fly fixed --run $(DEMO_DIR)/standard-original-code-paper-seed0 --video \
		--output-dir $(DEMO_DIR)/flight-standard
	$(BIN)/quadnav fly fixed --run $(DEMO_DIR)/persistent-paper-seed0 --video \
		--output-dir $(DEMO_DIR)/flight-persistent
	@echo
	@echo "demo figures: $(DEMO_DIR)/overview.png (loss, success, best paths), $(DEMO_DIR)/summary.md,"
	@echo "              $(DEMO_DIR)/flight-*/flight.mp4, flight_3d.png, tracking.png"

bench: install
	$(BIN)/python benchmarks/bench_planners.py --skip-slow
	$(BIN)/python benchmarks/bench_dstar_lite.py
	$(BIN)/python benchmarks/bench_env.py
	$(BIN)/python benchmarks/bench_learner.py --torch-episodes 10
	$(BIN)/python benchmarks/bench_flight.py
	$(BIN)/python benchmarks/bench_bench.py
	$(BIN)/python benchmarks/bench_worldgen.py --seeds 10

clean:
	rm -rf $(VENV) runs
