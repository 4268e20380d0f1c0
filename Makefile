# gearrattle — the few targets a user needs. Each sets up .venv itself.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
export PYTHONHASHSEED := 0
export MPLBACKEND := Agg

.PHONY: all derive check-generated test bench run figures clean

all: test

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[derive,test,bench]'
	touch $(STAMP)

## derive: regenerate generated/ from derive/ (skipped when sources are unchanged)
derive: $(STAMP)
	$(BIN)/python -m derive --out generated

## check-generated: regenerate into a temporary folder and diff against generated/
check-generated: $(STAMP)
	$(BIN)/python -m derive --check generated

## test: check-generated, then the test suite
test: $(STAMP) check-generated
	$(BIN)/python -m pytest

## bench: speed targets, as ratios against baselines measured in the same run
bench: $(STAMP)
	$(BIN)/python -m bench

## run: the main job on the paper's Fig. 17 parameters
run: $(STAMP)
	$(BIN)/gearrattle orbits

figures: $(STAMP)
	$(BIN)/gearrattle figure all --out figures

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache
