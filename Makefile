# harmonic-hdl: the two commands a new user runs are `make demo` and `make test`.
# Every target creates/refreshes the local virtual environment .venv from pyproject.toml.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
JOBS   ?= 2
DEMO   ?= build/demo

export PYTHONWARNINGS ?= error::DeprecationWarning:amaranth

.PHONY: help venv test test-slow demo synth bench report clean check-iverilog

help:
	@echo "make demo       plan on a bundled real map, write the picture (build/demo)"
	@echo "make test       the test suite (fast; needs Icarus Verilog)"
	@echo "make test-slow  the large simulations too"
	@echo "make synth      Yosys Virtex-4 area of one node and one cluster"
	@echo "make bench      speed benchmarks (JSON + table in build/bench)"
	@echo "make clean      remove build outputs and the virtual environment"

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $@

venv: $(STAMP)

check-iverilog:
	@command -v iverilog >/dev/null 2>&1 || { \
	  echo "Icarus Verilog is missing: apt-get install iverilog"; exit 1; }

test: $(STAMP) check-iverilog
	$(PY) -m pytest -q -n $(JOBS) -m "not slow"

test-slow: $(STAMP) check-iverilog
	$(PY) -m pytest -q -n $(JOBS) -m slow

demo: $(STAMP)
	$(BIN)/harmonic plan examples/maps/movingai/den009d.map \
	  --goal 12,28 --goal 41,7 --spread 6 --out $(DEMO)
	@echo "demo: picture $(DEMO)/potential.png, summary $(DEMO)/summary.json"

synth: $(STAMP)
	$(PY) -m gen.synth --unit node
	$(PY) -m gen.synth --unit cluster

bench: $(STAMP)
	$(PY) -m sim.bench --out build/bench

clean:
	rm -rf build sim_build $(VENV) *.egg-info
