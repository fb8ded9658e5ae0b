# make run: set up .venv and explore the cube with the MuJoCo hand (the default job). make test: set up .venv, run all checks.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL := disable

.PHONY: run test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# The CPU build of torch first: it lies on this machine's disk; an unpinned torch would pull CUDA.
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[dev,rl,ray]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/haptics explore --object cube --world mujoco --landmarks 12 --learner clone --steps 5000 --out runs/explore-cube.json --record runs/explore-cube.rrd

test: $(STAMP) lint
	$(BIN)/python -m pytest -q -n auto --dist loadgroup  # one test process per core (pytest-xdist); grouped tests share a worker

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: $(STAMP)
	$(BIN)/python scripts/bench_explore.py

clean:
	rm -rf $(VENV) runs .pytest_cache .ruff_cache
