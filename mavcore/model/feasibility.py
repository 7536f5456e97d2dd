"""Rotor thrusts needed to fly a reference exactly: is a trajectory + scenario flyable at all?

For a quadrotor the position and yaw are flat outputs: along a reference they fix the thrust,
the attitude, the body rates and the torques, hence (through the allocation inverse) every
rotor's thrust. Where a needed rotor thrust is above T_max or below zero, no control law can
track the reference exactly there, whatever its gains or learning. Used by
`gcs reproduce 000` (its feasibility table: gcs_cli/reproduce/paper000.py) and
studies/report_seed000.py to say where seed 000's Table 4 is not reachable.

Model (the plant's, sitl_plant.physics.dynamics, NED / FRD; seed 000 sec. 2 in z-up form):

    m a = m g e3 - T R e3 - D (v - w) + F_ext          ->  T R e3 = m (g e3 - a) - D (v - w) + F_ext
    J w_dot + w x J w = tau - D_r w + tau_ext            ->  tau = J w_dot + w x J w + D_r w - tau_ext
    [T, tau_x, tau_y, tau_z] = E [T_1 .. T_4]            ->  T_i = (E^-1 [T, tau])_i

with a, v the reference's acceleration and velocity, w the scenario's wind, F_ext (NED) and
tau_ext (FRD) its force and torque, D = drag_lin_n_s_m (NED), D_r = drag_rot_nm_s_rad (FRD),
E the airframe's effectiveness matrix (mavcore.model.allocation). The attitude R is the
flat-output one (body -z along the needed force, heading yaw_ref: mavcore.model.control_math.
thrust_vector_attitude, PX4's bodyzToAttitude); body rates w = vee(R^T R_dot) and w_dot by
central differences of R on the grid dt_s (O(dt^2)). The rotors' gyroscopic term J_r w_r x w is
left out (J_r = 1.2e-5 kg m^2 on seed000: < 0.01 N m at the rates here, against the 0.1-4.5 N m
compared). The scenario is sampled at the reference state, i.e. as if the vehicle flew it.

Pure: the caller loads the airframe and the scenario; nothing here reads a file.
"""
from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple

import numpy as np

from mavcore.model.control_math import thrust_vector_attitude
from mavcore.model.rotation import dcm
from mavcore.model.airframe import GRAVITY_M_S2
from mavcore.model.state import VehicleState

_EDGE_SAMPLES = 2        # central differences of R, then of w: 2 grid points lost at each end


class RotorDemand(NamedTuple):
    """Rotor thrusts needed along a reference (allocation order of mavcore.model.allocation).

    t_s: evaluation times (s); thrust_rotor_n: (len(t_s), 4) needed thrust per rotor (N, may be
    negative: a rotor would have to push downwards); t_max_n, t_min_n: the bounds compared with
    (N); time_above_max_s / time_below_min_s: total time some rotor is above / below them (s);
    time_infeasible_s: the union of the two; peak_ratio: max over time and rotors of
    T_i / T_max; min_thrust_n: the lowest T_i needed (N); windows_s: the infeasible intervals
    (start, end, s).
    """

    t_s: np.ndarray
    thrust_rotor_n: np.ndarray
    t_max_n: float
    t_min_n: float
    time_above_max_s: float
    time_below_min_s: float
    time_infeasible_s: float
    peak_ratio: float
    min_thrust_n: float
    windows_s: tuple[tuple[float, float], ...]

    @property
    def span_s(self) -> float:
        """Length of the evaluated interval (s)."""
        return float(self.t_s[-1] - self.t_s[0]) if len(self.t_s) else 0.0


def required_rotor_speed_rad_s(demand: RotorDemand, k_thrust_n_s2: float) -> float:
    """Smallest rotor_max_rad_s whose T_max covers the largest needed thrust (rad/s)."""
    return math.sqrt(max(0.0, float(demand.thrust_rotor_n.max())) / k_thrust_n_s2)


def _windows(t: np.ndarray, bad: np.ndarray, dt_s: float) -> tuple[tuple[float, float], ...]:
    out: list[tuple[float, float]] = []
    start = prev = None
    for ti in t[bad]:
        if start is None:
            start = ti
        elif ti - prev > 1.5 * dt_s:
            out.append((float(start), float(prev)))
            start = ti
        prev = ti
    if start is not None:
        out.append((float(start), float(prev)))
    return tuple(out)


def _vee(s: np.ndarray) -> np.ndarray:
    """(n, 3, 3) skew matrices -> (n, 3) vectors (the part antisymmetric in the last two axes)."""
    return 0.5 * np.stack([s[:, 2, 1] - s[:, 1, 2], s[:, 0, 2] - s[:, 2, 0],
                           s[:, 1, 0] - s[:, 0, 1]], axis=1)


def rotor_demand(airframe: Any, sample: Callable[[float], Any],
                 scenario: Any = None, t0_s: float = 0.0, t1_s: float = 10.0,
                 dt_s: float = 1e-3, t_min_n: float = 0.0) -> RotorDemand:
    """Per-rotor thrusts (N) that fly ``sample`` exactly on ``airframe`` in ``scenario``.

    airframe: mavcore.model.airframe Airframe (its physics: mass, inertia, drag, E, T_max); the scenario's
    mass / inertia mismatch, if any, is applied (the plant's airframe). sample: t_s ->
    a reference sample with pos_ned_m, vel_ned_m_s, acc_ned_m_s2, yaw_rad (offboard's
    ReferenceSample, a trajectory's sample), sampled on [t0_s, t1_s] only
    (trajectories hold their end values outside their duration). scenario: None (calm) or an
    object with sample(t_s, dt_s, VehicleState) -> ExternalInput and apply_mismatch(airframe)
    (the plant's Scenario, or gcs_cli.reproduce.truth's reading of a scenario file).
    t_min_n: lower bound compared with (N; 0: rotors cannot reverse).
    Evaluated on t0_s + 2 dt_s .. t1_s - 2 dt_s (the differences need neighbours).
    """
    af = scenario.apply_mismatch(airframe) if scenario is not None else airframe
    n = int(round((t1_s - t0_s) / dt_s)) + 1
    if n < 2 * _EDGE_SAMPLES + 1:
        raise ValueError(f"interval {t0_s}..{t1_s} s too short for dt_s {dt_s}")
    m, g = af.mass_kg, GRAVITY_M_S2
    drag = np.asarray(af.drag_lin_n_s_m)
    thrust = np.empty(n)
    r_mats = np.empty((n, 3, 3))
    tau_ext = np.zeros((n, 3))
    for j in range(n):
        t = t0_s + j * dt_s
        ref = sample(t)
        vel = np.asarray(ref.vel_ned_m_s)
        force_ext, wind = np.zeros(3), np.zeros(3)
        if scenario is not None:
            state = VehicleState.at_rest(tuple(ref.pos_ned_m), ref.yaw_rad)._replace(
                vel_ned_m_s=tuple(ref.vel_ned_m_s))
            ext = scenario.sample(t, dt_s, state)
            force_ext, wind = np.asarray(ext.force_ned_n), np.asarray(ext.wind_ned_m_s)
            tau_ext[j] = ext.torque_frd_nm
        # f = -T R e3: the force the rotors must add to gravity, drag and F_ext to give m a.
        f = m * np.asarray(ref.acc_ned_m_s2) - m * g * np.array([0.0, 0.0, 1.0]) \
            + drag * (vel - wind) - force_ext
        thrust[j] = float(np.linalg.norm(f))
        r_mats[j] = dcm(thrust_vector_attitude(tuple(f), ref.yaw_rad, math.pi / 2))
    # w = vee(R^T R_dot) at 1..n-2, w_dot at 2..n-3 (central differences).
    r_dot = (r_mats[2:] - r_mats[:-2]) / (2.0 * dt_s)
    omega = _vee(np.einsum("nji,njk->nik", r_mats[1:-1], r_dot))
    omega_dot = (omega[2:] - omega[:-2]) / (2.0 * dt_s)
    w = omega[1:-1]
    sl = slice(_EDGE_SAMPLES, n - _EDGE_SAMPLES)
    inertia = np.asarray(af.inertia_kg_m2)
    tau = inertia * omega_dot + np.cross(w, inertia * w) + np.asarray(af.drag_rot_nm_s_rad) * w \
        - tau_ext[sl]
    wrench = np.column_stack([thrust[sl], tau])
    rotors = wrench @ np.asarray(af.allocation_matrix()).T
    t = t0_s + dt_s * np.arange(n)[sl]
    t_max = af.max_thrust_per_rotor_n
    above = rotors.max(axis=1) > t_max
    below = rotors.min(axis=1) < t_min_n
    bad = above | below
    return RotorDemand(t, rotors, t_max, t_min_n, float(above.sum() * dt_s),
                       float(below.sum() * dt_s), float(bad.sum() * dt_s),
                       float(rotors.max() / t_max), float(rotors.min()),
                       _windows(t, bad, dt_s))


__all__ = ["RotorDemand", "rotor_demand", "required_rotor_speed_rad_s"]
