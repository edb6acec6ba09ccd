# Two commands do all the set-up: `make train` and `make test`. Each builds .venv when missing,
# installing torch 2.13.0 first so that the project's `torch>=` is already met: the CPU build where
# pip's own configuration serves it (this project's machines), else from TORCH_INDEX when given
# (plain PyPI serves Linux the CUDA build: `make TORCH_INDEX=https://download.pytorch.org/whl/cpu test`).
PYTHON ?= python3
TORCH_INDEX ?=
VENV ?= .venv
# the exact versions the suite last passed with; `make CONSTRAINTS=` takes the newest pyproject.toml allows
CONSTRAINTS ?= constraints.txt
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: train test bench lint clean

$(STAMP): pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet torch==2.13.0 $(if $(TORCH_INDEX),--index-url $(TORCH_INDEX))
	$(PY) -m pip install --quiet $(if $(CONSTRAINTS),-c $(CONSTRAINTS)) -e ".[dev,ray,warp,export]"
	touch $(STAMP)

train: $(STAMP)
	$(PY) recipes/ppo_mol.py $(ARGS)

# one worker a core (tests are mostly single-threaded subprocess runs); the Ray tests, which kill
# Ray workers by name, share one worker
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadgroup $(ARGS)

bench: $(STAMP)
	$(PY) benchmarks/env_throughput.py

lint: $(STAMP)
	$(VENV)/bin/ruff check mol_torchrl recipes tests benchmarks

clean:
	rm -rf $(VENV)
