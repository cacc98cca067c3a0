# platoonlab: `make run` reproduces the paper's experiment, `make test` runs the tests.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip

.PHONY: run test lint bench findings clean

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

# Stamps re-install when pyproject.toml changes.
$(VENV)/.run-installed: pyproject.toml | $(VENV)/bin/python
	$(PIP) install --quiet -e .
	touch $@

$(VENV)/.test-installed: pyproject.toml | $(VENV)/bin/python
	$(PIP) install --quiet -e '.[test,mujoco,dart,sweep,tune,bench,export,gym]'
	touch $@ $(VENV)/.run-installed

run: $(VENV)/.run-installed
	$(VENV)/bin/platoonlab paper --out results/paper

# Tests run on up to 4 processes (2 on a 2-core machine): the suite is mostly compiling and
# waiting on subprocesses, so two workers about halve it.
test: $(VENV)/.test-installed
	$(PY) -m pytest -q -n auto --maxprocesses=4

lint: $(VENV)/.test-installed
	$(VENV)/bin/ruff check src tests bench

bench: $(VENV)/.test-installed
	$(PY) -m bench

# Reruns every experiment the README quotes (a few minutes): docs/findings.json,
# docs/findings.md and the README's generated blocks.
findings: $(VENV)/.test-installed
	$(VENV)/bin/platoonlab findings --out docs --readme README.md

clean:
	rm -rf $(VENV) results .pytest_cache
