"""The C accelerators are optional for a user (setup.py builds them when it can), so the tests
that compare them with the Python reference skip where they were not built. `make test` (and
so CI) sets SITL_REQUIRE_ACCEL=1: there a missing build is a failure, not a silent skip."""
from __future__ import annotations

import os

import pytest

from sitl_plant.firmware.control import cascade
from sitl_plant.physics import dynamics

REQUIRED = os.environ.get("SITL_REQUIRE_ACCEL") == "1"


@pytest.mark.skipif(not REQUIRED, reason="SITL_REQUIRE_ACCEL is not 1 (make test sets it)")
@pytest.mark.parametrize("module", [dynamics, cascade], ids=["physics", "onboard tick"])
def test_accelerators_are_built_where_required(module):
    assert os.environ.get("SITL_PURE_PYTHON") != "1", "SITL_PURE_PYTHON=1 disables them"
    assert "c" in module.BACKENDS and module.BACKEND == "c", module.__name__
