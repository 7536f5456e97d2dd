"""Suggested per-airframe parameter overrides, derived from the airframe's physics.

Reasoning (docs/onboard-control.md, "Gains for other airframes"): the rate law outputs a
normalised torque, and one unit of it produces the angular acceleration

    alpha_i = max_torque_frd_nm[i] / I_ii          (rad/s^2 per unit normalised torque)

so the loop gain that matters for stability is K_acc_i = P_i * alpha_i (1/s), likewise for I
and D. PX4's defaults are tuned for its x500, but in PX4's torque unit, which is not ours: PX4
normalises the allocation columns (ControlAllocationPseudoInverse::normalizeControlAllocation-
Matrix) so that a unit roll/pitch command has an actuator column of norm sqrt(n/2) and a unit
yaw command a largest entry of 1. On the x500 one PX4 unit is PX4_UNIT_X500 of ours
(sqrt 2 for roll/pitch, 2 for yaw; px4_torque_unit() computes it from a mix matrix). The target
loop gain is therefore what PX4's defaults give on its x500,

    K_ref_i = P_px4_i * PX4_UNIT_X500_i * alpha_x500_i,   and   P_i = K_ref_i / alpha_i

(same for I_i, D_i). The integrator limit and FF are left at PX4's values. The attitude and
position loops are in rate and acceleration units (PX4's design) and carry over unchanged; only
MPC_THR_HOVER must match the airframe (hover_throttle). Pure: reads only the records passed in.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

from .params import default_values

if TYPE_CHECKING:
    from mavcore.model.airframe import Airframe

# alpha of mavcore/model/airframes/x500.toml (quad-x, arm 0.246 m, T_max 8.549 N,
# I = 0.02167/0.02167/0.04): 2.974/0.02167, 2.974/0.02167, 0.2736/0.04 rad/s^2.
# tests/test_control_cascade.py checks both constants against the file and the mixer.
X500_AUTHORITY_RAD_S2: tuple[float, float, float] = (137.26, 137.26, 6.839)
PX4_UNIT_X500: tuple[float, float, float] = (math.sqrt(2.0), math.sqrt(2.0), 2.0)

_AXES = ("ROLL", "PITCH", "YAW")


def authority_rad_s2(airframe: "Airframe") -> tuple[float, float, float]:
    """Angular acceleration (rad/s^2, FRD) per unit normalised torque, per axis."""
    mt = airframe.max_torque_frd_nm
    inertia = airframe.inertia_kg_m2
    return (mt[0] / inertia[0], mt[1] / inertia[1], mt[2] / inertia[2])


def px4_torque_unit(mix_matrix: Sequence[Sequence[float]]) -> tuple[float, float, float]:
    """Size of PX4's normalised torque unit in ours, from our mix matrix (rows rotors, columns
    roll, pitch, yaw, thrust): PX4 scales roll/pitch columns to norm sqrt(n/2) (the larger of
    the two sets the scale) and the yaw column to a largest entry of 1."""
    n = len(mix_matrix)
    norm = [math.sqrt(sum(row[k] ** 2 for row in mix_matrix)) for k in range(3)]
    rp = math.sqrt(n / 2.0) / max(norm[0], norm[1])
    yaw = 1.0 / max(abs(row[2]) for row in mix_matrix)
    return (rp, rp, yaw)


def suggest_params(airframe: "Airframe", digits: int = 4) -> dict[str, float]:
    """Parameter overrides for the airframe's `[params]` table (rate gains and hover thrust)."""
    d = default_values()
    alpha = authority_rad_s2(airframe)
    out: dict[str, float] = {}
    for i, axis in enumerate(_AXES):
        scale = PX4_UNIT_X500[i] * X500_AUTHORITY_RAD_S2[i] / alpha[i]
        for term in ("P", "I", "D"):
            name = f"MC_{axis}RATE_{term}"
            out[name] = round(d[name] * scale, digits)
    out["MPC_THR_HOVER"] = round(airframe.hover_throttle, 3)
    return out
