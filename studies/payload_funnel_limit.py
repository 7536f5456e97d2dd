"""How close to 004's funnel the plant's payload physics lets any law stay: the best margin
kappa(t) - e_px(t) over the first 0.6 s from 004's reset (e_px(0) = 0.25 m), flown open-loop at
maximum effort, against what the funnel needs.

    python -m studies.payload_funnel_limit        # about 10 s wall

004's funnel kappa(t) = (0.3 - 0.02) e^(-0.8 t) + 0.02 m starts 0.05 m above the error and falls
at 0.224 m/s, so the payload must move 0.25 - kappa(t) relative to the reference by every t:
0.8 mm by 0.25 s, 9.7 mm by 0.30 s, 42 mm by 0.50 s ("needed" below).
The payload hangs from the vehicle: it accelerates only once the cable tilts, the cable only
once the vehicle has moved, the vehicle only once it has tilted, and the tilt only once the
rotors have changed speed (30 ms) and the torque has turned the body (J 0.03 kg m^2). The linear
pendulum (omega^2 = g / l) answers a vehicle acceleration a_Q(t) with
x_L(t) = int_0^t a_Q(s) k(t - s) ds, k(u) = u - sin(omega u) / omega ~ omega^2 u^3 / 6: even an
instant 10 m/s^2 moves the payload only 19 mm by 0.25 s.

The manoeuvres, each on the plant's closed loop (studies.payload_harness.fly, 004's scenario):

- attitude mode (the plant's PX4-like attitude loop): a tilt step of ``tilt`` degrees away from
  the error at t = 0, the thrust holding the pair's weight (capped at the rotors' maximum),
  held for 0.35 s;
- torque mode (the rotors' maximum): full collective, the pitch torque at its maximum until
  t1, at minus its maximum until t2 (t2 = t1: no braking, the body keeps turning), then 0; t1
  and t2 searched.

The result (docs/controllers/ftc004.md, "Status"): the funnel can be kept, but only at the edge
of the physics: in attitude mode by a tilt step of 60 degrees or more (+0.2 to +0.9 mm; 50
degrees: -0.6 mm, 30 degrees: -8 mm), in torque mode by a maximum-torque kick of 0.03 to
0.06 s that leaves the body turning, through about 55 degrees at t = 0.3 s (at best +1.5 mm;
with the turn braked, at best -2 mm). Started one control period (10 ms) late, as a law over
the link starts, none of them keeps it (-0.8 mm in torque mode, -1.5 mm in attitude mode).
"""
from __future__ import annotations

import math
import sys
import time

from mavcore.model.airframe import GRAVITY_M_S2, load_airframe
from mavcore.model.control_math import thrust_vector_attitude
from mavcore.model.rotation import dcm
from offboard.controllers.base import AttitudeCommand, TorqueCommand
from offboard.controllers.funnel import Funnel
from studies.payload_harness import AIRFRAME, fly

HORIZON_S = 0.6
LINK_START_S = 0.01              # the first command over the link: one 100 Hz period late
FUNNEL = Funnel()


class _OpenLoop:
    """A payload 'law' that flies a fixed manoeuvre and records e_px (no feedback on it)."""

    def __init__(self, mode: str, command) -> None:
        self.name, self.mode, self.command = "open_loop", mode, command
        self.log: list[tuple[float, float]] = []

    def update(self, est, ref, dt):
        b3 = dcm(est.q_wxyz)[2][2]
        self.log.append((ref.t_s, est.payload.pos_ned_m[0] - ref.pos_ned_m[0],
                         math.degrees(math.acos(max(-1.0, min(1.0, b3))))))
        return self.command(ref.t_s, est)

    def margin(self) -> tuple[float, float, float]:
        """(min over t of kappa(t) - e_px(t) (m), the t of it, the tilt then (deg))."""
        return min((FUNNEL.at(t)[0] - e, t, tilt) for t, e, tilt in self.log)


def attitude_step(tilt_deg: float, hold_s: float = 0.35, start_s: float = 0.0) -> _OpenLoop:
    """The step from start_s (before it: level, the pair's weight), held until hold_s."""
    af = load_airframe(AIRFRAME)
    w = (af.mass_kg + 0.6) * GRAVITY_M_S2          # the pair's weight (004's 0.6 kg payload)
    tilt = math.radians(tilt_deg)

    def command(t, est):
        s = -1.0 if start_s <= t < hold_s else 0.0    # e_px > 0: accelerate south
        u = (s * w * math.tan(tilt), 0.0, -w)
        f = min(math.hypot(u[0], u[2]), af.max_total_thrust_n)
        return AttitudeCommand(f, thrust_vector_attitude(u, 0.0, 1.5), 0.0)
    return _OpenLoop("attitude", command)


def torque_bang(t1_s: float, t2_s: float, start_s: float = 0.0) -> _OpenLoop:
    """From start_s (before it: no torque, the hover collective), times counted from it."""
    af = load_airframe(AIRFRAME)
    tau = af.max_torque_frd_nm[1]
    hover = (af.mass_kg + 0.6) * GRAVITY_M_S2

    def command(t, est):
        if t < start_s:
            return TorqueCommand(hover, (0.0, 0.0, 0.0))
        t -= start_s
        pitch = tau if t < t1_s else (-tau if t < t2_s else 0.0)   # nose up: accelerate south
        return TorqueCommand(af.max_total_thrust_n, (0.0, pitch, 0.0))
    return _OpenLoop("torque", command)


def needed_m(t_s: float) -> float:
    """The payload's displacement relative to the reference that the funnel needs by t_s (m):
    0.25 m - kappa(t) (the reset starts the payload on the reference's velocity and
    acceleration)."""
    return 0.25 - FUNNEL.at(t_s)[0]


def pendulum_m(t_s: float, a_m_s2: float, l_m: float = 0.8) -> float:
    """The linear pendulum's payload displacement by t_s for an instant, constant vehicle
    acceleration a (m/s^2): a (t^2/2 - (1 - cos omega t) / omega^2)."""
    w2 = GRAVITY_M_S2 / l_m
    return a_m_s2 * (t_s * t_s / 2.0 - (1.0 - math.cos(math.sqrt(w2) * t_s)) / w2)


def run(argv=None) -> list[str]:
    lines = ["needed by t (mm): " + ", ".join(
        f"{t:.2f} s {needed_m(t) * 1e3:.1f}" for t in (0.25, 0.3, 0.4, 0.5)),
        "instant 10 m/s^2, linear pendulum (mm): " + ", ".join(
        f"{t:.2f} s {pendulum_m(t, 10.0) * 1e3:.1f}" for t in (0.25, 0.3, 0.4, 0.5)),
        "", "| manoeuvre | min margin (mm) | at t (s) |", "|---|---|---|"]
    lines[-2:] = ["| manoeuvre | min margin (mm) | at t (s) | tilt then (deg) |",
                  "|---|---|---|---|"]
    for tilt in (20, 30, 40, 50, 60, 70, 80):
        law = attitude_step(tilt)
        fly(law, HORIZON_S, 100.0)
        m, t, tl = law.margin()
        lines.append(f"| attitude mode, {tilt} deg step | {m * 1e3:+.1f} | {t:.2f} | {tl:.0f} |")
    for label, ks in (("braked", (1.5, 1.8, 2.0, 2.2)), ("not braked", (1.0,))):
        best = None
        grid = [(t1, k) for t1 in (0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.1, 0.12, 0.16, 0.3)
                for k in ks]
        for t1, k in grid:
            law = torque_bang(t1, t1 * k)
            fly(law, HORIZON_S, 100.0)
            m, t, tl = law.margin()
            if best is None or m > best[0]:
                best = (m, t, tl, t1, t1 * k)
        m, t, tl, t1, t2 = best
        lines.append(f"| torque mode, max-torque kick {label}, best of {len(grid)} (t1 {t1:.2f} s, "
                     f"t2 {t2:.3f} s) | {m * 1e3:+.1f} | {t:.2f} | {tl:.0f} |")
    # over the link the law starts one control period after the reset (its node flies the
    # reset period with its hold law, docs/closed-loop.md): the two best, 10 ms late
    late = [("attitude mode, 80 deg step", attitude_step(80, start_s=LINK_START_S))]
    late += [(f"torque mode, kick not braked (t1 {t1:.2f} s)", torque_bang(t1, t1, LINK_START_S))
             for t1 in (0.03, 0.04, 0.05, 0.06)]
    for label, law in late:
        fly(law, HORIZON_S, 100.0)
        m, t, tl = law.margin()
        lines.append(f"| {label}, from 10 ms (as over the link) | {m * 1e3:+.1f} | {t:.2f} | "
                     f"{tl:.0f} |")
    return lines


def main(argv=None) -> int:
    t0 = time.perf_counter()
    print("Seed 004's funnel from e_px(0) = 0.25 m: the best margin kappa - e_px in the first "
          f"{HORIZON_S:g} s at maximum effort (negative: outside)")
    print("\n".join(run(argv)))
    print(f"\n({time.perf_counter() - t0:.1f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
