# gyroblock: two commands do everything on a fresh machine: `make run` and `make test`.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.gyroblock-installed

.PHONY: run test bench venv clean

$(STAMP): environment.txt pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade "pip>=23"
	$(PY) -m pip install --quiet -r environment.txt
	$(PY) -m pip install --quiet --no-build-isolation --no-deps -e .
	$(PY) -m ipykernel install --sys-prefix --name gyroblock --display-name "Python (gyroblock)" >/dev/null
	@touch $(STAMP)

venv: $(STAMP)

# One BLAS thread per process: the package's linear algebra is on 3x3..9x9 matrices, where BLAS
# threads only add overhead (a 6x6 triangular solve: 7.7 ms with two threads, 0.04 ms with one),
# and `run` already puts the notebooks on parallel kernels.
BLAS1 := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
# Byte-code caching on even where the environment turns it off (PYTHONDONTWRITEBYTECODE): a run
# starts tens of Python processes (workers, kernels, subprocesses), each of which would otherwise
# compile the package from source again (`import gyroblock`: 0.85 s uncached, 0.6 s cached).
RUNENV := env -u PYTHONDONTWRITEBYTECODE $(BLAS1)
# compiled once before the processes start, not by each of them at once on a fresh checkout
COMPILE := $(PY) -m compileall -q gyroblock >/dev/null

run: $(STAMP)
	@$(RUNENV) $(COMPILE)
	$(RUNENV) $(PY) -m gyroblock run --out results/

# Two workers (pytest-xdist), one per core: the notebook kernels and the unit tests share the
# machine; each notebook run is executed once for the session (tests/conftest.py).
test: $(STAMP)
	@$(RUNENV) $(COMPILE)
	$(RUNENV) $(PY) -m pytest -q -n 2

bench: $(STAMP)
	$(RUNENV) $(PY) -m gyroblock.bench

clean:
	rm -rf results/ .pytest_cache .hypothesis
