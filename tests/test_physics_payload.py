"""The Subsystem hook of sitl_plant/physics/payload.py (seed 004's payload is added later)."""
from __future__ import annotations

import pytest

from sitl_plant.physics import dynamics as dyn
from mavcore.model.airframe import load_airframe
from sitl_plant.physics.payload import NO_SUBSYSTEM, Subsystem, step_coupled
from mavcore.model.state import ExternalInput

MODEL = load_airframe("seed004")
DT = 1e-3


class ClockAndPull:
    """Test subsystem: its state is a clock (x' = 1) and it pulls the vehicle with a constant
    force and torque, so its effect equals the same ExternalInput on the plain step."""

    n_states = 1
    force = (0.3, -0.2, 4.0)
    torque = (0.01, 0.0, -0.02)

    def derivative(self, x_vehicle, x_sub, model, ext):
        return (1.0,), self.force, self.torque


def test_subsystems_satisfy_the_protocol():
    assert isinstance(NO_SUBSYSTEM, Subsystem) and isinstance(ClockAndPull(), Subsystem)


def test_no_subsystem_reproduces_the_plain_step_exactly():
    wind = ExternalInput(wind_ned_m_s=(2.0, 1.0, 0.0))
    s = s_ref = dyn.hover_state(MODEL)
    u = (0.6, 0.4, 0.5, 0.45)
    for _ in range(200):
        s, sub = step_coupled(s, (), u, DT, MODEL, NO_SUBSYSTEM, wind)
        s_ref = dyn.py_step_n(s_ref, u, DT, 1, MODEL, wind)
        assert sub == ()
    assert s == s_ref


def test_subsystem_wrench_and_state_are_integrated():
    pull = ClockAndPull()
    s = s_ref = dyn.hover_state(MODEL, (0.0, 0.0, -0.05))   # low: it will be pulled down
    sub = (0.0,)
    ext = ExternalInput(force_ned_n=pull.force, torque_frd_nm=pull.torque)
    u = (MODEL.hover_throttle,) * 4
    for _ in range(500):
        s, sub = step_coupled(s, sub, u, DT, MODEL, pull)
        s_ref = dyn.py_step_n(s_ref, u, DT, 1, MODEL, ext)
    assert sub[0] == pytest.approx(0.5, abs=1e-12)
    flat, flat_ref = dyn.flatten_state(s), dyn.flatten_state(s_ref)
    assert max(abs(a - b) for a, b in zip(flat, flat_ref)) < 1e-12
    assert s.pos_ned_m[2] == 0.0       # the pull counted in ground contact: it rests on the ground


def test_wrong_subsystem_state_length_is_rejected():
    with pytest.raises(ValueError):
        step_coupled(dyn.hover_state(MODEL), (0.0, 1.0), (0.5,) * 4, DT, MODEL, ClockAndPull())
