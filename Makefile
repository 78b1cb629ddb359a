# virtualwheel: the two commands of the README.
#   make run   installs into .venv and makes the default sample, pour to measured surface, in ./out/
#   make test  installs into .venv and runs the test suite
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
THREADS ?= 2
EXTRAS ?= test,lammps

.PHONY: install run test validate bench bench-study clean

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[$(EXTRAS)]'
	touch $@

install: $(VENV)/.installed

run: install
	$(VENV)/bin/virtualwheel run A46K5V --threads $(THREADS) --out out

test: install
	$(PY) -m pytest -q

validate: install
	$(PY) benchmarks/convergence.py --n-edge 25 --seeds 0 --threads $(THREADS)

bench: install
	$(PY) benchmarks/throughput.py --threads 1 2

bench-study: install
	$(PY) benchmarks/paper_study.py --preset paper --out benchmarks/out/paper

clean:
	rm -rf out benchmarks/out .pytest_cache
