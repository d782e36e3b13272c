# seatvib: the two commands of the README.
#   make demo   set up .venv if needed, then run the main job
#   make test   set up .venv if needed, then lint (ruff, mypy) and run the whole test suite (every tier)
#   make fleet-demo  a small fleet report of the sample bags (out/fleet/)
#   make test-fast   the unit tier only (no DDS, no executables): under a minute
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: all setup demo fleet-demo test test-fast lint bench clean
all: demo

setup:
	@bash tools/bootstrap.sh

demo: setup
	@$(BIN)/demo --output $(OUT)

# a small fleet report of the sample bags (bags/), on an embedded Dask cluster
fleet-demo: setup
	@$(BIN)/analyze_fleet bags --out $(OUT)/fleet --vehicle-from parent --overwrite

lint: setup
	@$(BIN)/ruff check ros_ws tests bench tools
	@$(BIN)/ruff format --check ros_ws tests bench tools
	@$(BIN)/mypy

# two pytest-xdist workers (a module is one unit, in the order tests/conftest.py gives: the
# slow modules first, not xdist's largest-first); WORKERS=0 runs serially
WORKERS ?= 2
PYTEST_N = $(if $(filter 0,$(WORKERS)),,-n $(WORKERS) --dist loadgroup --no-loadscope-reorder)

test: lint
	@$(BIN)/python -m pytest tests $(PYTEST_N)

test-fast: setup
	@$(BIN)/python -m pytest tests -m unit -q $(PYTEST_N)

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf out build install log ros_ws/build ros_ws/install ros_ws/log
