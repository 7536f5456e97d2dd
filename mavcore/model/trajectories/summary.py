"""Sampling and feasibility summary of a trajectory (pure; an airframe *name* is loaded lazily).

The thrust and tilt a reference needs follow from its acceleration alone: a quadrotor's thrust
is along its body z axis, so to follow acc_ned (m/s^2) it must produce the specific force
f = acc - g, g = (0, 0, +9.80665) m/s^2 in NED.  Thrust needed = mass * |acc - g| (N), tilt
needed = angle between -f and up = atan2(|f_horizontal|, g - acc_down) (more than 90 deg means
the reference accelerates down faster than gravity).  Drag, rotor dynamics and the attitude
loop's own demands are ignored: a verdict of "feasible" is necessary, not sufficient.  The
limits are PX4's: MPC_TILTMAX_AIR (default 35 deg) and a thrust margin (default 90 % of the
airframe's max_total_thrust_n, keeping some authority for attitude control).

A reference that jumps (``traj.jumps_s()``: square's step profile) asks for infinite speed,
acceleration and thrust at each jump, and a tilt whose direction the jump alone decides; its
samples cannot show that (they report the rests between the steps).  The summary then gives
speed, acceleration and thrust as inf and tilt as nan ("not computable") at the first jump, the
jump times in jumps_t_s, and a verdict that says so and quotes the peaks between the steps:
not feasible with an airframe, as no airframe flies a step exactly.
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

from .base import GRAVITY_M_S2, ReferenceSample, Trajectory, TrajectoryError


class TrajectorySummary(NamedTuple):
    """Peaks over the sampled trajectory (world NED, SI units) and a feasibility verdict."""

    kind: str
    duration_s: float
    dt_s: float
    start_speed_m_s: float            # speed at t = 0; > 0 means "fly to start_sample() first"
    peak_speed_m_s: float
    peak_speed_t_s: float
    peak_acc_m_s2: float
    peak_acc_t_s: float
    peak_tilt_rad: float
    peak_tilt_t_s: float
    peak_specific_thrust_m_s2: float  # |acc - g|, thrust per unit mass
    peak_specific_thrust_t_s: float
    peak_thrust_n: float | None       # mass * peak specific thrust (None: no airframe)
    available_thrust_n: float | None  # airframe max_total_thrust_n
    feasible: bool | None             # None: no airframe given
    verdict: str
    jumps_t_s: tuple[float, ...] = ()  # steps of the reference: the peaks above are unbounded


def sample_times(duration_s: float, dt_s: float) -> list[float]:
    """0, dt, 2 dt, ... up to duration_s, with duration_s itself always included (s)."""
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0.0):
        raise TrajectoryError(f"dt_s={dt_s!r} must be a positive finite number of seconds")
    n = int(math.floor(duration_s / dt_s + 1e-9))
    times = [i * dt_s for i in range(n + 1)]
    if duration_s - times[-1] > 1e-9 * max(1.0, duration_s):
        times.append(duration_s)
    return times


def samples(traj: Trajectory, dt_s: float) -> list[ReferenceSample]:
    """traj sampled at sample_times(traj.duration_s, dt_s)."""
    return [traj.sample(t) for t in sample_times(traj.duration_s, dt_s)]


def _norm(v: tuple[float, float, float]) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def _needs(acc: tuple[float, float, float]) -> tuple[float, float]:
    """(specific thrust |acc - g| in m/s^2, tilt in rad) needed to follow acc (NED)."""
    up = GRAVITY_M_S2 - acc[2]
    horiz = math.hypot(acc[0], acc[1])
    return math.hypot(horiz, up), math.atan2(horiz, up)


def _first(peak: tuple[float, float]) -> float:
    return peak[0]


def _first_over(needs: list[tuple[float, float, float]], column: int, limit: float,
                t_peak_s: float) -> str:
    """' (first over the limit at t=...)' when that is earlier than the peak, else ''."""
    t_first = next(row[0] for row in needs if row[column] > limit)
    return f" (first at t={t_first:.2f} s)" if t_first < t_peak_s - 1e-9 else ""


def _resolve_airframe(airframe: Any) -> Any:
    if isinstance(airframe, str):   # a shipped airframe name or a path: the one lazy import
        from mavcore.model.airframe import load_airframe
        return load_airframe(airframe)
    for attr in ("mass_kg", "max_total_thrust_n"):
        if not hasattr(airframe, attr):
            raise TrajectoryError(f"airframe {airframe!r} has no {attr}; pass an Airframe "
                                  "(mavcore.model.airframe) or an airframe name")
    return airframe


def summarize(traj: Trajectory, airframe: Any = None, dt_s: float = 0.01,
              tilt_limit_deg: float = 35.0, thrust_margin: float = 0.9) -> TrajectorySummary:
    """Peaks of speed, acceleration, tilt and thrust over traj, sampled every dt_s (s).

    airframe: None, an airframe name/path (loaded with sitl_plant's load_airframe), or any
    object with mass_kg and max_total_thrust_n.  Infeasible when the thrust needed exceeds
    thrust_margin * max_total_thrust_n or the tilt needed exceeds tilt_limit_deg; the verdict
    names the quantity, its peak, the time of the peak and, if earlier, when it first exceeds
    the limit.
    """
    if not 0.0 < thrust_margin <= 1.0 or not 0.0 < tilt_limit_deg < 90.0:
        raise TrajectoryError(f"thrust_margin={thrust_margin!r} must be in (0, 1] and "
                              f"tilt_limit_deg={tilt_limit_deg!r} in (0, 90)")
    pts = samples(traj, dt_s)
    speed = acc = tilt = spec = (-1.0, 0.0)
    needs = []
    for s in pts:
        v, a = _norm(s.vel_ned_m_s), _norm(s.acc_ned_m_s2)
        f, th = _needs(s.acc_ned_m_s2)
        needs.append((s.t_s, f, th))
        speed = max(speed, (v, s.t_s), key=_first)
        acc = max(acc, (a, s.t_s), key=_first)
        tilt = max(tilt, (th, s.t_s), key=_first)
        spec = max(spec, (f, s.t_s), key=_first)
    thrust_n = available = feasible = None
    tilt_deg = math.degrees(tilt[0])
    tilt_txt = f"tilt {tilt_deg:.1f} deg at t={tilt[1]:.2f} s"
    if airframe is None:
        verdict = (f"no airframe given: peak specific thrust {spec[0]:.2f} m/s^2 at "
                   f"t={spec[1]:.2f} s, {tilt_txt} (limit {tilt_limit_deg:g} deg)")
    else:
        af = _resolve_airframe(airframe)
        name = getattr(af, "name", "airframe")
        thrust_n, available = af.mass_kg * spec[0], af.max_total_thrust_n
        thrust_txt = f"thrust {thrust_n:.1f} N at t={spec[1]:.2f} s"
        problems = []
        if thrust_n > thrust_margin * available:
            since = _first_over(needs, 1, thrust_margin * available / af.mass_kg, spec[1])
            problems.append(f"{thrust_txt} exceeds {thrust_margin * 100:.0f} % of the "
                            f"{available:.1f} N available{since}")
        if tilt_deg > tilt_limit_deg:
            since = _first_over(needs, 2, math.radians(tilt_limit_deg), tilt[1])
            problems.append(f"{tilt_txt} exceeds the {tilt_limit_deg:g} deg tilt limit{since}")
        feasible = not problems
        verdict = (f"infeasible on {name}: " + "; ".join(problems) if problems else
                   f"feasible on {name}: peak {thrust_txt} ({100 * thrust_n / available:.0f} % "
                   f"of {available:.1f} N), peak {tilt_txt} (limit {tilt_limit_deg:g} deg)")
    jumps_s = getattr(traj, "jumps_s", None)
    jumps = tuple(jumps_s()) if jumps_s is not None else ()
    if jumps:
        verdict, feasible = _unbounded(jumps, verdict, airframe is not None, feasible)
        inf, first = math.inf, jumps[0]
        speed = acc = spec = (inf, first)
        tilt = (math.nan, first)
        thrust_n = None if thrust_n is None else inf
    return TrajectorySummary(traj.name, traj.duration_s, dt_s, _norm(pts[0].vel_ned_m_s),
                             speed[0], speed[1], acc[0], acc[1], tilt[0], tilt[1],
                             spec[0], spec[1], thrust_n, available, feasible, verdict, jumps)


def _unbounded(jumps: tuple[float, ...], sampled: str, with_airframe: bool,
               feasible: bool | None) -> tuple[str, bool | None]:
    """(verdict, feasible) of a reference that jumps at the times jumps (s); sampled is the
    verdict over its samples, i.e. between the jumps."""
    at = ", ".join(f"{t:.2f}" for t in jumps)
    head, _, between = sampled.partition(": ")
    text = (f"the reference steps (jumps in position or yaw) at t={at} s, where the speed, "
            "acceleration and thrust it asks for are infinite and the tilt is not computable: "
            f"the planner cannot bound them; between the steps ({head}): {between}")
    if not with_airframe:
        return f"no airframe given: {text}", None
    name = head.split(" on ", 1)[-1]
    return f"not feasible on {name} as given: {text}", False
