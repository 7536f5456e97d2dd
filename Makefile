# Two commands do everything on a fresh machine with Python 3.11 and pip:
#   make demo   create .venv, install, run the main job
#   make test   create .venv, install with the test extra, run the whole suite
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python

.PHONY: demo test bench clean

$(VENV)/.installed-test: pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

$(VENV)/.installed-bench: $(VENV)/.installed-test
	$(PY) -m pip install -q -e '.[test,bench]'
	touch $@

demo: $(VENV)/.installed-test
	$(VENV)/bin/gcs demo

test: $(VENV)/.installed-test
	SITL_REQUIRE_ACCEL=1 $(PY) -m pytest -q -n 4

bench: $(VENV)/.installed-bench
	$(PY) -m benchmarks

clean:
	rm -rf $(VENV) build *.egg-info
