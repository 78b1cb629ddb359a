# virtualwheel: the two commands of the README.
#   make run   installs into .venv and makes the default sample, pour to measured surface, in ./out/
#   make test  installs into .venv and runs the test suite
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
# the pinned versions every install here takes (constraints.txt says why);
# `make test CONSTRAINTS= VENV=.venv-latest` installs the newest allowed instead
CONSTRAINTS ?= constraints.txt
PINS := $(if $(CONSTRAINTS),-c $(CONSTRAINTS))
BUILD_PINS := $(if $(CONSTRAINTS),--build-constraint $(CONSTRAINTS))
THREADS ?= 2
# pytest workers of `make test`, each test file whole on one worker (tests/conftest.py)
TEST_WORKERS ?= 2

# the suite as on another processor: numpy's AVX loops off and numba's code for a
# generic x86-64, so vectorised math differs in its last bits as between machines
OTHER_CPU := NPY_DISABLE_CPU_FEATURES="X86_V3 AVX2 FMA3 F16C AVX BMI BMI2 LZCNT MOVBE" \
	NUMBA_CPU_NAME=generic

.PHONY: install install-lammps run test test-fast test-other-cpu validate bench bench-study bench-engines \
	bench-scaling bench-measure clean

$(VENV)/.installed: pyproject.toml $(CONSTRAINTS)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip $(PINS)
	$(PY) -m pip install --quiet $(PINS) $(BUILD_PINS) -e '.[test]'
	touch $@

# the LAMMPS backend's optional extra (GPL LAMMPS + MPICH, ~400 MB): for the tests
$(VENV)/.lammps: $(VENV)/.installed
	$(PY) -m pip install --quiet $(PINS) $(BUILD_PINS) -e '.[test,lammps]'
	touch $@

install: $(VENV)/.installed

install-lammps: $(VENV)/.lammps

run: install
	$(VENV)/bin/virtualwheel run A46K5V --threads $(THREADS) --out out

test: install-lammps
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder

# the analytic and unit tests alone (no engine, no command): the edit-test loop
test-fast: install
	$(PY) -m pytest -q -n $(TEST_WORKERS) -m "not slow"

test-other-cpu: install-lammps
	$(OTHER_CPU) $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder

validate: install
	$(PY) benchmarks/validation/convergence.py --n-edge 25 --seeds 0 --threads $(THREADS)

bench: install
	$(PY) benchmarks/speed/throughput.py --threads 1 2

# the backend against a plain LAMMPS deck on 1 and 2 ranks (~22 min), the engines side
# by side at their best (~18 min), the presses of both (~17 min)
bench-engines: install-lammps
	$(PY) benchmarks/speed/lammps_deck.py --cases plain,backend --steps 20000 --repeats 3
	$(VENV)/bin/mpiexec -n 2 $(PY) benchmarks/speed/lammps_deck.py --cases plain,backend \
		--steps 20000 --repeats 3 --ranks-label 2
	$(PY) benchmarks/speed/engine_ratio.py
	$(PY) benchmarks/speed/engines.py --out benchmarks/out/engines

# LAMMPS' weak and strong scaling and the 1e6 / 1e7 estimate (~7 min; the standard
# command's steps from benchmarks/out/standard-lammps, made first if missing)
bench-scaling: install-lammps
	test -f benchmarks/out/standard-lammps/press.json || $(VENV)/bin/virtualwheel press \
		A46K5V --engine lammps --np 2 --quiet --out benchmarks/out/standard-lammps
	$(PY) benchmarks/speed/lammps_scaling.py

# measured maps of 1000-4000 points square: peak memory and wall (~3 min)
bench-measure: install
	$(PY) benchmarks/speed/measure_large.py

bench-study: install
	$(PY) benchmarks/speed/paper_study.py --preset paper --out benchmarks/out/paper

clean:
	rm -rf out benchmarks/out .pytest_cache
