# cmtools: every target sets up .venv on a fresh machine (Python >= 3.11 and make only).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
CORE   := $(VENV)/.installed-core

.PHONY: all venv test demo bench validate clean

all: test

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# set-up also compiles the numba kernels once (about 20 s cold; cached beside the modules),
# so the test workers and the first demo do not each pay it
$(STAMP): $(PY) pyproject.toml
	$(PY) -m pip install --quiet -e ".[test]"
	$(PY) -m cmtools._warmup
	touch $(STAMP)

# the demo needs the package only (no test tools)
$(CORE): $(PY) pyproject.toml
	$(PY) -m pip install --quiet -e .
	$(PY) -m cmtools._warmup
	touch $(CORE)

venv: $(STAMP)

# one pytest worker per core; tests sharing a costly session fixture run on one worker
test: $(STAMP)
	$(PY) -m pytest -q -n auto --dist loadgroup

demo: $(CORE)
	$(PY) -m cmtools demo

bench: $(STAMP)
	$(PY) benchmarks/run.py

validate: $(STAMP)
	$(PY) benchmarks/validate.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
