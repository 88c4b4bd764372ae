# Two commands set everything up: `make demo` and `make test`. Nothing is installed by hand.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv demo test fuzz bench quality clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip setuptools wheel
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/vimantic demo --data .demo

# Two workers (pytest-xdist), a test file per worker at a time: module fixtures are built once.
TEST_WORKERS ?= 2

test: $(STAMP)
	bash .ci/install-browser
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

# Property and schema fuzzing at length (≥ 1,000 cases per property) and the long SIGKILL run; `make test` runs a few dozen.
fuzz: $(STAMP)
	$(BIN)/python -m pytest tests/fuzz -m fuzz --hypothesis-profile=fuzz

bench: $(STAMP)
	$(BIN)/pip install --quiet -e '.[test,bench]'
	$(BIN)/python -m bench

# Map quality of the paper's fusion and the default one on simulated houses (issue 11), every house listed.
quality: $(STAMP)
	$(BIN)/python -m bench.bench_quality

clean:
	rm -rf $(VENV) .demo build dist *.egg-info
