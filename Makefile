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

run: $(STAMP)
	$(PY) -m gyroblock run --out results/

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) -m gyroblock.bench

clean:
	rm -rf results/ .pytest_cache .hypothesis
