"""Per-iteration tracking metrics, accumulated tick by tick (pure, plain floats).

Position error e(t) = p(t) - p_ref(t) (NED, m). Attitude error: the angle between the vehicle's
attitude and the reference attitude implied by the reference itself (differential flatness:
thrust axis along g - a_ref, heading yaw_ref), so the metric does not depend on the law flown.
ISE = integral |e|^2 dt, IAE = integral |e| dt; settling time = first time after which |e| stays
below the settling tolerance until the end; violations = ticks with |e| above the error bound
(if one is set); saturations = ticks whose command had to be clamped by the node.
"""
from __future__ import annotations

import math
from typing import NamedTuple

G_M_S2 = 9.80665


class IterationMetrics(NamedTuple):
    iteration: int
    samples: int
    duration_s: float
    rmse_pos_m: float
    rmse_att_rad: float
    max_err_pos_m: float
    ise_m2_s: float
    iae_m_s: float
    settling_time_s: float     # NaN if the error never settles within the run
    violations: int
    saturations: int

    def as_named_values(self) -> dict[str, float]:
        """NAMED_VALUE_FLOAT names (at most 10 characters) of docs/protocol.md."""
        return {"ITER": float(self.iteration), "RMSE_POS": self.rmse_pos_m,
                "RMSE_ATT": self.rmse_att_rad, "EMAX_POS": self.max_err_pos_m,
                "ISE": self.ise_m2_s, "IAE": self.iae_m_s, "T_SETTLE": self.settling_time_s,
                "VIOL": float(self.violations), "SAT": float(self.saturations),
                "DUR": self.duration_s}


def flat_attitude_z(acc_ned_m_s2) -> tuple[float, float, float]:
    """Unit body z (FRD, down-ish) in NED for the reference acceleration: along a - g."""
    zx, zy, zz = -acc_ned_m_s2[0], -acc_ned_m_s2[1], G_M_S2 - acc_ned_m_s2[2]
    n = math.sqrt(zx * zx + zy * zy + zz * zz) or 1.0
    return (zx / n, zy / n, zz / n)   # thrust pushes along -z_body, so z_body = (g - a)/|.|


def attitude_error_rad(q_wxyz, acc_ref_ned_m_s2, yaw_ref_rad: float) -> float:
    """Angle (rad) between the vehicle attitude and the flatness reference attitude."""
    w, x, y, z = q_wxyz
    # body z axis of the vehicle in NED: third column of R(q)
    bz = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
    rz = flat_attitude_z(acc_ref_ned_m_s2)
    tilt = math.acos(max(-1.0, min(1.0, bz[0] * rz[0] + bz[1] * rz[1] + bz[2] * rz[2])))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    dyaw = (yaw - yaw_ref_rad + math.pi) % (2 * math.pi) - math.pi
    return math.sqrt(tilt * tilt + dyaw * dyaw)


class MetricsAccumulator:
    def __init__(self, iteration: int, settle_tol_m: float = 0.1, error_bound_m: float = 0.0):
        self.iteration = iteration
        self.settle_tol_m = settle_tol_m
        self.error_bound_m = error_bound_m
        self.n = 0
        self.sum_e2 = self.sum_att2 = self.ise = self.iae = self.max_e = 0.0
        self.t_first = self.t_last = None
        self.last_unsettled_t = None
        self.violations = self.saturations = 0

    def add(self, t_s: float, dt_s: float, pos_ned_m, ref, q_wxyz, saturated: bool) -> float:
        """Add one tick; returns |e| (m)."""
        p, r = pos_ned_m, ref.pos_ned_m
        e2 = (p[0] - r[0]) ** 2 + (p[1] - r[1]) ** 2 + (p[2] - r[2]) ** 2
        e = math.sqrt(e2)
        a = attitude_error_rad(q_wxyz, ref.acc_ned_m_s2, ref.yaw_rad)
        self.n += 1
        self.sum_e2 += e2
        self.sum_att2 += a * a
        self.ise += e2 * dt_s
        self.iae += e * dt_s
        self.max_e = max(self.max_e, e)
        if self.t_first is None:
            self.t_first = t_s
        self.t_last = t_s
        if e > self.settle_tol_m:
            self.last_unsettled_t = t_s
        if self.error_bound_m > 0 and e > self.error_bound_m:
            self.violations += 1
        if saturated:
            self.saturations += 1
        return e

    def result(self) -> IterationMetrics:
        n = max(self.n, 1)
        t0 = self.t_first or 0.0
        if self.last_unsettled_t is None:
            settle = 0.0
        elif self.last_unsettled_t >= (self.t_last or 0.0):
            settle = math.nan
        else:
            settle = self.last_unsettled_t - t0
        return IterationMetrics(self.iteration, self.n, (self.t_last or 0.0) - t0,
                                math.sqrt(self.sum_e2 / n), math.sqrt(self.sum_att2 / n),
                                self.max_e, self.ise, self.iae, settle, self.violations,
                                self.saturations)
