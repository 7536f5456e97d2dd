"""Hook for bodies attached to the vehicle with their own state (seed 004's cable-suspended payload).

Seed 004 (004_cf4a66b9fcae3b79.txt, model section) splits the system into payload translation,
cable swing and quadrotor rotation, coupled through the cable tension.  That fits one protocol:
a Subsystem owns extra state, integrates it with its own derivative, and acts on the vehicle only
through a wrench (force NED at the centre of mass, torque FRD).  Its derivative sees the vehicle
state, the airframe (so it can compute thrust from rotor speeds, which a rigid-cable tension law
needs) and the environment.

Nothing here is on the hot path: dynamics.step()/step_n() never look for a subsystem.  A vehicle
with a subsystem is advanced by step_coupled(), a pure-Python RK4 over the joint state that
reuses the vehicle derivative of dynamics.py unchanged (the wrench is added to ExternalInput's
force and torque), so the core needs no rewrite when a payload model is added.  Ground contact is
applied to the vehicle as in dynamics.py, with the subsystem's force counted in the net vertical
force; a subsystem handles its own contact, if any.
"""
from __future__ import annotations

from typing import Protocol, Sequence, runtime_checkable

from . import dynamics as _dyn
from mavcore.model.airframe import Airframe
from mavcore.model.state import NO_EXTERNAL, ZERO3, ExternalInput, MotorCommand, Vec3, VehicleState


@runtime_checkable
class Subsystem(Protocol):
    """A body coupled to the vehicle: its own state plus a wrench on the vehicle."""

    n_states: int     # length of the subsystem state vector

    def derivative(self, x_vehicle: Sequence[float], x_sub: Sequence[float], model: Airframe,
                   ext: ExternalInput) -> tuple[Sequence[float], Vec3, Vec3]:
        """(d x_sub / dt, force on the vehicle NED (N), torque on the vehicle FRD (N*m)).

        x_vehicle is the flat 17-float vehicle state (dynamics.flatten_state order).
        """
        ...


class NoSubsystem:
    """The no-op subsystem: no state, no wrench (a vehicle without payload)."""

    n_states = 0

    def derivative(self, x_vehicle: Sequence[float], x_sub: Sequence[float], model: Airframe,
                   ext: ExternalInput) -> tuple[Sequence[float], Vec3, Vec3]:
        return (), ZERO3, ZERO3


NO_SUBSYSTEM = NoSubsystem()


def _with_wrench(e: Sequence[float], force_ned_n: Vec3, torque_frd_nm: Vec3) -> list[float]:
    return [e[0], e[1], e[2],
            e[3] + force_ned_n[0], e[4] + force_ned_n[1], e[5] + force_ned_n[2],
            e[6] + torque_frd_nm[0], e[7] + torque_frd_nm[1], e[8] + torque_frd_nm[2]]


def step_coupled(state: VehicleState, sub_state: Sequence[float], motor_cmd: MotorCommand,
                 dt_s: float, model: Airframe, subsystem: Subsystem,
                 ext: ExternalInput = NO_EXTERNAL) -> tuple[VehicleState, tuple[float, ...]]:
    """One RK4 step of dt_s (s) of vehicle + subsystem; returns (vehicle state, subsystem state).

    With NO_SUBSYSTEM this reproduces dynamics.py_step_n(..., n=1, ...) exactly.
    """
    _dyn._check_step_args(dt_s, 1)
    if len(sub_state) != subsystem.n_states:
        raise ValueError(f"sub_state has {len(sub_state)} values, the subsystem "
                         f"declares {subsystem.n_states}")
    c = _dyn.coefficients(model)
    e = _dyn.flatten_external(ext)
    oc = _dyn.rotor_commands(motor_cmd, c)
    nv = _dyn.N_STATE

    def joint(x: list[float]) -> list[float]:
        xv, xs = x[:nv], x[nv:]
        dxs, force, torque = subsystem.derivative(xv, xs, model, ext)
        return _dyn._deriv(xv, oc, c, _with_wrench(e, force, torque)) + list(dxs)

    h = dt_s
    x0 = x = _dyn.flatten_state(state) + [float(v) for v in sub_state]
    k1 = joint(x)
    k2 = joint([a + 0.5 * h * b for a, b in zip(x, k1)])
    k3 = joint([a + 0.5 * h * b for a, b in zip(x, k2)])
    k4 = joint([a + h * b for a, b in zip(x, k3)])
    h6 = h / 6.0
    x = [a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
    xv, xs = x[:nv], x[nv:]
    _, force, torque = subsystem.derivative(xv, xs, model, ext)
    _dyn._normalise_and_contact(xv, x0, c, _with_wrench(e, force, torque), dt_s)
    return _dyn.unflatten_state(xv), tuple(xs)
