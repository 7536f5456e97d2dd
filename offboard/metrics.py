"""Per-iteration tracking metrics, accumulated tick by tick (pure, plain floats).

Position error e(t) = p(t) - p_ref(t) (NED, m). Attitude error: the angle between the vehicle's
attitude and the reference attitude implied by the reference itself (differential flatness:
thrust axis along g - a_ref, heading yaw_ref), so the metric does not depend on the law flown.
ISE = integral |e|^2 dt, IAE = integral |e| dt; settling time = first time after which |e| stays
below the settling tolerance until the end; violations = ticks with |e| above the error bound
(if one is set); saturations = ticks whose command had to be clamped by the node.

Attitude-axis metrics (AttitudeAccumulator; seed 002 Table 4, 002_012cba0d8ba4afb8.txt sec. 5):
per Euler channel the settling time, overshoot and IAE of axis_metrics below
(2 % band of the step), over the attitude test's window; control effort and chattering of the
torque command, for every torque-mode run.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from mavcore.model.airframe import GRAVITY_M_S2
from offboard.controllers.funnel import Funnel
from offboard.controllers.smc import wrap_pi

SETTLE_BAND = 0.02   # settling band: fraction of the step (002 gives none)


class AxisMetrics(NamedTuple):
    """One channel over a window: settling time (s after t0; NaN if it never settles in the
    window or is not the stepped axis), overshoot (% of the step), IAE (rad s), RMS torque (N m),
    chattering = total variation of the torque command (N m), max |error| (rad)."""

    settling_time_s: float
    overshoot_pct: float
    iae_rad_s: float
    effort_rms_nm: float
    chattering_nm: float
    max_abs_err_rad: float


def axis_metrics(t: Sequence[float], err: Sequence[float], tau: Sequence[float],
                 t_from_s: float, t_to_s: float, step_rad: float | None) -> AxisMetrics:
    """Metrics of one channel on [t_from_s, t_to_s); step_rad: the step size (None: no step).
    err = angle - reference (rad); tau: the torque command of that channel (N m)."""
    idx = [k for k, tk in enumerate(t) if t_from_s <= tk < t_to_s]
    if len(idx) < 2:
        return AxisMetrics(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan)
    dt = t[idx[1]] - t[idx[0]]
    iae = sum(abs(err[k]) for k in idx) * dt
    rms = math.sqrt(sum(tau[k] ** 2 for k in idx) / len(idx))
    chat = sum(abs(tau[idx[j]] - tau[idx[j - 1]]) for j in range(1, len(idx)))
    emax = max(abs(err[k]) for k in idx)
    settle = over = math.nan
    if step_rad:
        band = SETTLE_BAND * abs(step_rad)
        last_out = max((t[k] for k in idx if abs(err[k]) > band), default=None)
        if last_out is None:
            settle = 0.0
        elif last_out < t[idx[-1]]:   # back in the band before the window ends, and stays
            settle = last_out + dt - t_from_s
        over = max(0.0, max(math.copysign(1.0, step_rad) * err[k] for k in idx)) \
            / abs(step_rad) * 100.0
    return AxisMetrics(settle, over, iae, rms, chat, emax)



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
    zx, zy, zz = -acc_ned_m_s2[0], -acc_ned_m_s2[1], GRAVITY_M_S2 - acc_ned_m_s2[2]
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


# ---- attitude-axis metrics (seed 002 Table 4; studies/attitude_harness.py) -----------------------
AXIS_LETTERS = "RPY"   # roll, pitch, yaw in the NAMED_VALUE_FLOAT names (docs/protocol.md)


class AttitudeMetrics(NamedTuple):
    """Attitude metrics of one RUN: per axis (roll, pitch, yaw) studies.attitude_harness.AxisMetrics
    (None without an attitude reference); control effort = RMS of |torque command| (N m);
    chattering = total variation of the torque commands, summed over the axes (N m)."""

    axes: tuple | None
    effort_rms_nm: float
    chattering_nm: float

    def as_named_values(self) -> dict[str, float]:
        """NAMED_VALUE_FLOAT names (<= 10 characters) of docs/protocol.md, "Attitude tests"."""
        out: dict[str, float] = {}
        for letter, ax in zip(AXIS_LETTERS, self.axes or ()):
            out.update({f"SET_{letter}": ax.settling_time_s, f"OVS_{letter}": ax.overshoot_pct,
                        f"IAE_{letter}": ax.iae_rad_s})
        out.update({"EFFORT": self.effort_rms_nm, "CHAT": self.chattering_nm})
        return out


class AttitudeAccumulator:
    """Per control tick of the RUN: trial time, Euler error (measured - reference, rad, wrapped)
    and torque command (FRD, N m); metrics over [t_from_s, end) as the pure harness computes
    them (axis_metrics below), step_rad on step_axis for settling/overshoot."""

    def __init__(self, t_from_s: float = 0.0, step_axis: int | None = None,
                 step_rad: float | None = None):
        self.t_from_s, self.step_axis, self.step_rad = t_from_s, step_axis, step_rad
        self.t: list[float] = []
        self.err: list[tuple[float, float, float]] = []
        self.tau: list[tuple[float, float, float]] = []
        self.has_reference = False

    @classmethod
    def for_trajectory(cls, traj) -> "AttitudeAccumulator":
        """Window and step of an attitude test kind (mavcore/model/trajectories/attitude.py); a
        position trajectory: the whole run, no step."""
        if not hasattr(traj, "attitude"):
            return cls()
        return cls(traj.metrics_from_s, traj.axis_index, traj.step_rad)

    def add(self, t_s: float, euler_rad, euler_ref_rad, torque_frd_nm) -> None:
        """One tick; euler_ref_rad None without an attitude reference, torque_frd_nm None for an
        attitude-mode command (then there is nothing to measure)."""
        if torque_frd_nm is None:
            return
        self.t.append(t_s)
        self.tau.append(tuple(torque_frd_nm))
        if euler_ref_rad is None:
            self.err.append((0.0, 0.0, 0.0))
        else:
            self.has_reference = True
            self.err.append(tuple(wrap_pi(a - r) for a, r in zip(euler_rad, euler_ref_rad)))

    def result(self) -> AttitudeMetrics | None:
        """None when no torque command was recorded (attitude-mode law)."""
        if len(self.t) < 2:
            return None
        axes = tuple(axis_metrics(self.t, [e[i] for e in self.err], [u[i] for u in self.tau],
                                  self.t_from_s, math.inf,
                                  self.step_rad if i == self.step_axis else None)
                     for i in range(3))
        # without a reference the errors are zeros: only the torque columns mean something
        return AttitudeMetrics(axes if self.has_reference else None,
                               math.sqrt(sum(a.effort_rms_nm ** 2 for a in axes)),
                               sum(a.chattering_nm for a in axes))


# ---- payload metrics (seed 004's table, 004_cf4a66b9fcae3b79.txt "Simulation") ---------------
# 004's performance funnel kappa(t) = (kappa0 - kappa_inf) e^(-l t) + kappa_inf (m, m, 1/s), the
# bound the table's "max constraint violation" is measured against for every law (BSMC has no
# funnel of its own: it is judged by the same one).
FUNNEL_004 = Funnel()            # (kappa0, kappa_inf, decay rate) = (0.3 m, 0.02 m, 0.8 1/s)
PAYLOAD_SETTLE_FRACTION = 0.02   # settled: inside kappa_inf + 2 % of (kappa0 - kappa_inf)


def funnel_bound_m(t_s: float, funnel=FUNNEL_004) -> float:
    """kappa(t) (m) of funnel (a Funnel, or (kappa0, kappa_inf, decay rate))."""
    return Funnel(*funnel).at(t_s)[0]


class PayloadMetrics(NamedTuple):
    """Seed 004's indices of one RUN, per NED axis (N, E, D; 004's x, y, z up to sign):
    ISE (m^2 s), IAE (m s) of the payload position error; the largest amount (m) by which an
    axis error left the funnel +-kappa(t) (0: never) and the number of ticks it was outside;
    settling time (s): from the RUN's start until max_i |e_i| stays inside kappa_inf + 2 % of
    (kappa0 - kappa_inf) (004: "to 2 % of the final bound"; NaN if it never does)."""

    ise_m2_s: tuple[float, float, float]
    iae_m_s: tuple[float, float, float]
    max_violation_m: float
    violation_ticks: int
    settling_time_s: float

    def as_named_values(self) -> dict[str, float]:
        """NAMED_VALUE_FLOAT names (<= 10 characters) of docs/protocol.md, "Payload trials"."""
        out: dict[str, float] = {}
        for letter, ise, iae in zip("NED", self.ise_m2_s, self.iae_m_s):
            out[f"PISE_{letter}"], out[f"PIAE_{letter}"] = ise, iae
        out.update({"PVIOL": self.max_violation_m, "PVIOL_N": float(self.violation_ticks),
                    "PSETTLE": self.settling_time_s})
        return out


class PayloadAccumulator:
    """Per control tick of a payload law's RUN: trial time, payload position and reference
    (NED, m); the indices of PayloadMetrics against funnel (kappa0, kappa_inf, rate)."""

    def __init__(self, funnel=FUNNEL_004):
        self.funnel = Funnel(*funnel)
        k0, kinf, _ = self.funnel
        self.settle_band_m = kinf + PAYLOAD_SETTLE_FRACTION * (k0 - kinf)
        self.ise = [0.0, 0.0, 0.0]
        self.iae = [0.0, 0.0, 0.0]
        self.max_violation = 0.0
        self.violation_ticks = 0
        self.t_first = self.t_last = self.last_unsettled_t = None

    @classmethod
    def for_law(cls, ctrl) -> "PayloadAccumulator":
        """The law's own funnel where it has one (funnel: (kappa0, kappa_inf, rate)), else
        004's."""
        return cls(getattr(ctrl, "funnel", None) or FUNNEL_004)

    def add(self, t_s: float, payload_ned_m, ref_ned_m) -> None:
        dt = 0.0 if self.t_last is None or t_s <= self.t_last else t_s - self.t_last
        if self.t_first is None:
            self.t_first = t_s
        self.t_last = t_s
        kappa = funnel_bound_m(t_s - self.t_first, self.funnel)
        worst = 0.0
        for i in range(3):
            e = abs(payload_ned_m[i] - ref_ned_m[i])
            self.ise[i] += e * e * dt
            self.iae[i] += e * dt
            worst = max(worst, e)
        if worst > kappa:
            self.violation_ticks += 1
            self.max_violation = max(self.max_violation, worst - kappa)
        if worst > self.settle_band_m:
            self.last_unsettled_t = t_s

    def result(self) -> PayloadMetrics | None:
        if self.t_first is None:
            return None
        if self.last_unsettled_t is None:
            settle = 0.0
        elif self.last_unsettled_t >= self.t_last:
            settle = math.nan
        else:
            settle = self.last_unsettled_t - self.t_first
        return PayloadMetrics(tuple(self.ise), tuple(self.iae), self.max_violation,
                              self.violation_ticks, settle)
