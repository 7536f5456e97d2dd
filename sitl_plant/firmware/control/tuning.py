"""Suggested per-airframe parameter overrides, derived from the airframe's physics.

Reasoning (docs/onboard-control.md, "Gains for other airframes"): the rate law outputs a
normalised torque, and one unit of it produces the angular acceleration

    alpha_i = max_torque_frd_nm[i] / I_ii          (rad/s^2 per unit normalised torque)

so the loop gain that matters for stability is K_acc_i = P_i * alpha_i (1/s), and likewise for
I and D. PX4's default gains are tuned for the x500; keeping K_acc (and the I/P, D/P ratios)
equal to what the defaults give on the x500 transfers that tuning to any airframe:

    P_i = P_x500_i * alpha_x500_i / alpha_i        (same for I_i, D_i)

The integrator limit and FF stay as they are (already fractions of the authority / per rad/s).
The attitude and position loops are written in rate and acceleration units (PX4's design), so
they carry over unchanged; only MPC_THR_HOVER must match the airframe (hover_throttle).
This module is pure: it reads only the Airframe record passed in.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .params import default_values

if TYPE_CHECKING:
    from sitl_plant.physics.airframe import Airframe

# alpha_x500 = max_torque_frd_nm / inertia of sitl_plant/airframes/x500.toml (quad-x, arm
# 0.246 m, T_max 8.549 N, I = 0.02167/0.02167/0.04): 2.974/0.02167, 2.974/0.02167, 0.2736/0.04.
# tests/test_control_tuning.py checks these against the file so they cannot drift.
X500_AUTHORITY_RAD_S2: tuple[float, float, float] = (137.26, 137.26, 6.839)

_AXES = ("ROLL", "PITCH", "YAW")


def authority_rad_s2(airframe: "Airframe") -> tuple[float, float, float]:
    """Angular acceleration (rad/s^2, FRD) per unit normalised torque, per axis."""
    mt = airframe.max_torque_frd_nm
    inertia = airframe.inertia_kg_m2
    return (mt[0] / inertia[0], mt[1] / inertia[1], mt[2] / inertia[2])


def suggest_params(airframe: "Airframe", digits: int = 4) -> dict[str, float]:
    """Parameter overrides for the airframe's `[params]` table (rate gains and hover thrust)."""
    d = default_values()
    alpha = authority_rad_s2(airframe)
    out: dict[str, float] = {}
    for i, axis in enumerate(_AXES):
        scale = X500_AUTHORITY_RAD_S2[i] / alpha[i]
        for term in ("P", "I", "D"):
            name = f"MC_{axis}RATE_{term}"
            out[name] = round(d[name] * scale, digits)
    out["MPC_THR_HOVER"] = round(airframe.hover_throttle, 3)
    return out
