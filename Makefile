# gearrattle — the few targets a user needs. Each sets up .venv itself.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
export PYTHONHASHSEED := 0
export MPLBACKEND := Agg

.PHONY: all derive check-generated test bench run figures clean

all: test

# Two set-ups: running needs the runtime's own dependencies only (numpy, mpmath, numba,
# xarray, zarr, python-flint, tqdm: every command on one machine; `pip install -e
# '.[cluster]'` adds dask.distributed for --scheduler); deriving, testing and
# benchmarking add sympy, pytest (+ xdist), hypothesis, psutil, dask and scipy.
RUNSTAMP := $(VENV)/.installed-run

$(RUNSTAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e .
	touch $(RUNSTAMP)

$(STAMP): pyproject.toml $(RUNSTAMP)
	$(BIN)/python -m pip install -q -e '.[derive,test,bench]'
	touch $(STAMP)

## derive: regenerate generated/ from derive/ (skipped when sources are unchanged)
derive: $(STAMP)
	$(BIN)/python -m derive --out generated

## check-generated: regenerate into a temporary folder and diff against generated/
check-generated: $(STAMP)
	$(BIN)/python -m derive --check generated

## test: check-generated, then the test suite on every core (the long runs are in bench)
test: $(STAMP) check-generated
	$(BIN)/python -m pytest -n auto --dist loadfile -m "not long"

## bench: the long tests, then speed targets as ratios against baselines measured in the same run
bench: $(STAMP)
	$(BIN)/python -m pytest -n auto --dist loadfile -m long
	$(BIN)/python -m bench

## run: the main job on the paper's Fig. 17 parameters
run: $(RUNSTAMP)
	$(BIN)/gearrattle orbits

figures: $(RUNSTAMP)
	$(BIN)/gearrattle figure all --out figures

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache
