# Two commands do everything on a fresh machine with Python 3.11 and pip:
#   make demo   create .venv, install, run the main job
#   make test   create .venv, install with the test extra, run the whole suite
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
# MAVSDK-Python's gRPC wrapper (PyPI mavsdk < 4, with MAVSDK's C++ mavsdk_server bundled) cannot
# share a venv with the v4 native binding: the tests run its client scripts from this one.
GRPC_VENV ?= .venv-grpc

.PHONY: demo test bench clean

$(VENV)/.installed-test: pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

$(GRPC_VENV)/.installed:
	$(PYTHON) -m venv $(GRPC_VENV)
	$(GRPC_VENV)/bin/python -m pip install -q "mavsdk<4"
	touch $@

$(VENV)/.installed-bench: $(VENV)/.installed-test
	$(PY) -m pip install -q -e '.[test,bench]'
	touch $@

demo: $(VENV)/.installed-test
	$(VENV)/bin/gcs demo

test: $(VENV)/.installed-test $(GRPC_VENV)/.installed
	SITL_REQUIRE_ACCEL=1 SITL_MAVSDK_GRPC_PYTHON=$(GRPC_VENV)/bin/python $(PY) -m pytest -q -n 4 --dist worksteal

bench: $(VENV)/.installed-bench
	$(PY) -m benchmarks

clean:
	rm -rf $(VENV) $(GRPC_VENV) build *.egg-info
