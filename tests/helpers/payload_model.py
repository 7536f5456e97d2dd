"""A small pure model of seed 004's system for the payload laws' tests: a rigid body quadrotor
carrying a point mass on a massless, rigid (always taut) cable, 004's "dynamics" paragraph,
written as Sreenath, Lee and Kumar (IEEE CDC 2013) in NED:

    m_L a_L = m_L g e3 - T r + Delta_L,   m_Q a_Q = m_Q g e3 - f b3 + T r,
    T = m_L/(m_L+m_Q) (f (r . b3) + m_Q l |r_dot|^2) + m_Q/(m_L+m_Q) (r . Delta_L),
    l r_ddot = a_L - a_Q,   q_dot = 1/2 q (x) (0, W),   J W_dot = tau - W x J W,

integrated by RK4 at 1 kHz (r renormalised after each step). Actuators: thrust and torques
are applied as commanded within the airframe's limits (no rotor dynamics). Attitude mode: an
SO(3) PD loop at 250 Hz (Lee et al.'s attitude law, ~20 rad/s) stands in for the plant's
PX4-like cascade. Not the plant (sitl_plant/physics/payload.py is): an independent reference
for the laws alone, as the issue asks until the plant's payload physics is in."""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from mavcore.model.payload import PayloadState
from mavcore.model.rotation import dcm, q_normalize, vee_skew, matmul, transpose
from offboard.controllers.base import AttitudeCommand, TorqueCommand, VehicleEstimate

G = 9.80665


def _add(a, b, k=1.0):
    return tuple(a[i] + k * b[i] for i in range(len(a)))


class Model:
    def __init__(self, airframe, m_l=0.6, l=0.8, disturbance: Callable | None = None):
        self.mq, self.ml, self.l = airframe.mass_kg, m_l, l
        self.J = tuple(airframe.inertia_kg_m2)
        self.fmax = airframe.max_total_thrust_n
        self.tmax = tuple(airframe.max_torque_frd_nm)
        self.dist = disturbance or (lambda t: (0.0, 0.0, 0.0))

    def deriv(self, t, x, f, tau):
        pl, vl, r, rd, q, w = x[0:3], x[3:6], x[6:9], x[9:12], x[12:16], x[16:19]
        R = dcm(q)
        b3 = (R[0][2], R[1][2], R[2][2])
        d = self.dist(t)
        mq, ml, l = self.mq, self.ml, self.l
        rb3 = r[0] * b3[0] + r[1] * b3[1] + r[2] * b3[2]
        w2 = rd[0] ** 2 + rd[1] ** 2 + rd[2] ** 2
        rdist = r[0] * d[0] + r[1] * d[1] + r[2] * d[2]
        T = ml / (ml + mq) * (f * rb3 + mq * l * w2) + mq / (ml + mq) * rdist
        al = tuple((G if i == 2 else 0.0) - T * r[i] / ml + d[i] / ml for i in range(3))
        aq = tuple((G if i == 2 else 0.0) - f * b3[i] / mq + T * r[i] / mq for i in range(3))
        rdd = tuple((al[i] - aq[i]) / l for i in range(3))
        qd = (0.5 * (-q[1] * w[0] - q[2] * w[1] - q[3] * w[2]),
              0.5 * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1]),
              0.5 * (q[0] * w[1] + q[3] * w[0] - q[1] * w[2]),
              0.5 * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0]))
        J = self.J
        Jw = (J[0] * w[0], J[1] * w[1], J[2] * w[2])
        gyro = (w[1] * Jw[2] - w[2] * Jw[1], w[2] * Jw[0] - w[0] * Jw[2],
                w[0] * Jw[1] - w[1] * Jw[0])
        wd = tuple((tau[i] - gyro[i]) / J[i] for i in range(3))
        return vl + al + rd + rdd + qd + wd

    def step(self, t, x, f, tau, h):
        k1 = self.deriv(t, x, f, tau)
        k2 = self.deriv(t + h / 2, _add(x, k1, h / 2), f, tau)
        k3 = self.deriv(t + h / 2, _add(x, k2, h / 2), f, tau)
        k4 = self.deriv(t + h, _add(x, k3, h), f, tau)
        x = tuple(x[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(19))
        r = x[6:9]
        n = math.sqrt(sum(c * c for c in r))
        r = tuple(c / n for c in r)
        rd = x[9:12]
        dr = sum(r[i] * rd[i] for i in range(3))
        rd = tuple(rd[i] - dr * r[i] for i in range(3))
        return x[0:6] + r + rd + q_normalize(x[12:16]) + x[16:19]

    def estimate(self, t, x) -> VehicleEstimate:
        pl, vl, r, rd = x[0:3], x[3:6], x[6:9], x[9:12]
        pq = tuple(pl[i] - self.l * r[i] for i in range(3))
        vq = tuple(vl[i] - self.l * rd[i] for i in range(3))
        R = dcm(x[12:16])
        vq_frd = vq  # VehicleEstimate carries NED velocity
        return VehicleEstimate(t, pq, vq_frd, x[12:16], x[16:19], PayloadState(pl, vl))

    def attitude_loop(self, x, q_sp):
        """Lee et al.'s SO(3) PD (k_R/J 400 1/s^2, k_W/J 40 1/s): the plant's cascade's role."""
        R, Rd = dcm(x[12:16]), dcm(q_sp)
        e_r = vee_skew(matmul(transpose(Rd), R))
        w = x[16:19]
        J = self.J
        return tuple(J[i] * (-400.0 * e_r[i] - 40.0 * w[i]) for i in range(3))


class Run(NamedTuple):
    t: list
    e: list          # payload error (NED) per control update
    kappa: list
    law: object
    finite: bool


def fly(law, airframe, traj, duration_s, rate_hz, e0=(0.25, 0.0, 0.0), disturbance=None,
        m_l=0.6, l=0.8) -> Run:
    """The law flying the model from the reference's start with payload error e0 (NED),
    hanging at rest below the vehicle; returns the payload error at every control update."""
    m = Model(airframe, m_l, l, disturbance)
    ref0 = traj.sample(0.0)
    pl = tuple(ref0.pos_ned_m[i] + e0[i] for i in range(3))
    x = pl + tuple(ref0.vel_ned_m_s) + (0.0, 0.0, 1.0) + (0.0, 0.0, 0.0) + (1.0, 0, 0, 0) \
        + (0.0, 0.0, 0.0)
    h, n_ctrl = 0.001, int(round(1000.0 / rate_hz))
    att_every = 4
    ts, es, ks = [], [], []
    f, tau, q_sp = m.mq * G, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
    steps = int(round(duration_s / h))
    for k in range(steps):
        t = k * h
        if k % n_ctrl == 0:
            ref = traj.sample(t)
            cmd = law.update(m.estimate(t, x), ref, 1.0 / rate_hz)
            f = min(max(cmd.thrust_n, 0.0), m.fmax)
            if isinstance(cmd, TorqueCommand):
                tau = tuple(min(max(cmd.torque_frd_nm[i], -m.tmax[i]), m.tmax[i])
                            for i in range(3))
            else:
                q_sp = cmd.q_sp_wxyz
            ts.append(t)
            es.append(tuple(x[i] - ref.pos_ned_m[i] for i in range(3)))
            ks.append(getattr(law, "last_kappa_m", float("nan")))
        if isinstance(cmd, AttitudeCommand) and k % att_every == 0:
            tau = tuple(min(max(v, -m.tmax[i]), m.tmax[i])
                        for i, v in enumerate(m.attitude_loop(x, q_sp)))
        x = m.step(t, x, f, tau, h)
        if not all(v - v == 0.0 for v in x) or abs(x[0]) > 100:
            return Run(ts, es, ks, law, False)
    return Run(ts, es, ks, law, True)


def ise_iae(run: Run, dt: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    ise = tuple(sum(e[i] ** 2 for e in run.e) * dt for i in range(3))
    iae = tuple(sum(abs(e[i]) for e in run.e) * dt for i in range(3))
    return ise, iae


def delta_v_004(t: float) -> tuple[float, float, float]:
    """004's Delta_v = [0.2 sin 0.8t, 0.1 cos 0.6t, 0.15] N, z-up -> NED (y, z negated)."""
    return (0.2 * math.sin(0.8 * t), -0.1 * math.cos(0.6 * t), -0.15)
