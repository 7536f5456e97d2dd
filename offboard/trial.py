"""One learning iteration as the offboard node flies it: a pure state machine (no I/O).

Phases (docs/protocol.md):

  IDLE       no trial: hold where the vehicle is (re-captured while the plant is not in
             OFFBOARD, so a switch to OFFBOARD holds in place); the law is reset meanwhile.
  SWITCH     stream setpoints holding the start ("now") or the current point until the plant
             is in OFFBOARD; the node asks for the switch.
  RESET      (start mode "sim") the node sends the plant's reset to the start state (on the
             reference: position, heading, velocity); RUN begins with its ack.
  APPROACH   (start mode "fly-back") fly a smooth line to the trajectory's start at
             OFB_APPR_SPD, then settle: |e| < OFB_SETTLE_TOL and |v| < OFB_SETTLE_TOL / s for
             1 s, within OFB_APPR_TO.
  RUN        fly the reference from t = 0 to its duration; the learner records; metrics
             accumulate.
  HOLD       hold the final point; the iteration's result is out.

The node calls step() once per control tick with the estimate and the plant's mode, and acts on
the returned Step (which reference to fly, whether to learn, what to ask of the plant).
"""
from __future__ import annotations

import math
from enum import Enum
from typing import Any, NamedTuple

from mavcore.model.rotation import yaw_of
from offboard.metrics import IterationMetrics, MetricsAccumulator
from mavcore.model.trajectories import ReferenceSample

START_NOW, START_FLY_BACK, START_SIM_RESET = 0, 1, 2
SETTLE_HOLD_S = 1.0
ZERO3 = (0.0, 0.0, 0.0)


class Phase(Enum):
    IDLE = "idle"
    RESET = "reset"
    SWITCH = "switch"
    APPROACH = "approach"
    RUN = "run"
    HOLD = "hold"


class Step(NamedTuple):
    ref: ReferenceSample
    phase: Phase
    learning: bool           # the learner records this tick (RUN only)
    want_offboard: bool      # the node should switch the plant to OFFBOARD
    progress: int            # percent of RUN done (0..100)
    want_reset: bool = False  # the node should send the plant's reset to the start state now
    finished: IterationMetrics | None = None
    failed: str = ""


def elapsed_s(t_s: float, t0_s: float) -> float:
    """t_s - t0_s for times taken from µs timestamps (ODOMETRY time_usec * 1e-6), rounded back
    onto the µs grid: the float difference of two large times carries a rounding error that
    depends on when the trial started, and trials must not (lockstep runs are deterministic)."""
    return round((t_s - t0_s) * 1e6) * 1e-6


def hold_sample(pos_ned_m, yaw_rad: float, t_s: float = 0.0) -> ReferenceSample:
    return ReferenceSample(t_s, tuple(pos_ned_m), ZERO3, ZERO3, ZERO3, ZERO3, yaw_rad, 0.0, 0.0)


def _line(p0, p1, yaw: float, t: float, T: float) -> ReferenceSample:
    """Rest-to-rest quintic blend from p0 to p1 over T seconds (s = 10t^3 - 15t^4 + 6t^5)."""
    tau = min(max(t / T, 0.0), 1.0)
    s = tau ** 3 * (10 - 15 * tau + 6 * tau * tau)
    ds = 30 * tau * tau * (1 - tau) ** 2 / T
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / (T * T)
    d = tuple(b - a for a, b in zip(p0, p1))
    return ReferenceSample(t, tuple(a + s * x for a, x in zip(p0, d)), tuple(ds * x for x in d),
                           tuple(dds * x for x in d), ZERO3, ZERO3, yaw, 0.0, 0.0)


class TrialRunner:
    def __init__(self, trajectory: Any, settle_tol_m: float = 0.1, approach_speed_m_s: float = 1.0,
                 approach_timeout_s: float = 30.0, error_bound_m: float = 0.0):
        self.trajectory = trajectory
        self.settle_tol_m = settle_tol_m
        self.approach_speed_m_s = approach_speed_m_s
        self.approach_timeout_s = approach_timeout_s
        self.error_bound_m = error_bound_m
        self.phase = Phase.IDLE
        self.iteration = -1
        self.hold: ReferenceSample | None = None
        self._t0 = 0.0
        self._settled_since: float | None = None
        self.metrics: MetricsAccumulator | None = None

    @property
    def start(self) -> ReferenceSample:
        return self.trajectory.start_sample()

    def begin(self, k: int, start_mode: int, t_s: float, est) -> None:
        """Start iteration k (after the node has checked that the vehicle can fly it)."""
        self.iteration = k
        self._last_t = None
        self.metrics = MetricsAccumulator(k, self.settle_tol_m, self.error_bound_m)
        self._t0 = t_s
        self._start_mode = start_mode
        here = hold_sample(est.pos_ned_m, yaw_of(est.q_wxyz))
        # "now" holds the start; fly-back and sim reset hold where the vehicle is until the
        # plant is in OFFBOARD (a reset comes after the switch, so the trial starts at once)
        self.hold = self.start if start_mode == START_NOW else here
        self.phase = Phase.SWITCH

    def reset_done(self, t_s: float) -> None:
        """The plant acknowledged the reset: the next tick is the reference's t = 0."""
        if self.phase is Phase.RESET:
            self.phase, self._t0 = Phase.RUN, math.inf   # t0 taken at the first RUN tick

    def abort(self) -> None:
        self.phase = Phase.IDLE
        self.hold = None

    def step(self, est, t_s: float, plant_offboard: bool, saturated: bool = False) -> Step:
        ph = self.phase
        if ph is Phase.IDLE:
            if not plant_offboard or self.hold is None:
                self.hold = hold_sample(est.pos_ned_m, yaw_of(est.q_wxyz))
            return Step(self.hold, ph, False, False, 0)
        if ph is Phase.RESET:
            return Step(self.hold, ph, False, False, 0)
        if ph is Phase.SWITCH:
            if not plant_offboard:
                return Step(self.hold, ph, False, True, 0)
            if self._start_mode == START_SIM_RESET:
                self.phase = Phase.RESET
                return Step(self.hold, Phase.RESET, False, False, 0, want_reset=True)
            self._enter_after_switch(est, t_s)
            return self.step(est, t_s, plant_offboard, saturated)
        if not plant_offboard and ph is Phase.HOLD:   # the GCS took over after the run
            self.phase = Phase.IDLE
            return Step(self.hold, Phase.IDLE, False, False, 100)
        if not plant_offboard:  # someone took the vehicle out of OFFBOARD mid-iteration
            self.phase = Phase.IDLE
            return Step(self.hold, Phase.IDLE, False, False, 0,
                        failed="the vehicle left OFFBOARD mode during the iteration")
        if ph is Phase.APPROACH:
            return self._approach(est, t_s)
        if ph is Phase.RUN:
            return self._run(est, t_s, saturated)
        return Step(self.hold, ph, False, False, 100)

    def _enter_after_switch(self, est, t_s: float) -> None:
        if self._start_mode == START_FLY_BACK:
            self.phase, self._t0 = Phase.APPROACH, t_s
            self._from = tuple(est.pos_ned_m)
            dist = math.dist(self._from, self.start.pos_ned_m)
            self._approach_T = max(2.0, 1.875 * dist / self.approach_speed_m_s)  # peak speed
            self._settled_since = None
        else:
            self.phase, self._t0 = Phase.RUN, t_s

    def _approach(self, est, t_s: float) -> Step:
        t = elapsed_s(t_s, self._t0)
        ref = _line(self._from, self.start.pos_ned_m, self.start.yaw_rad, t, self._approach_T)
        if t >= self._approach_T:
            e = math.dist(est.pos_ned_m, self.start.pos_ned_m)
            v = math.sqrt(sum(c * c for c in est.vel_ned_m_s))
            if e < self.settle_tol_m and v < self.settle_tol_m:
                self._settled_since = self._settled_since if self._settled_since is not None \
                    else t_s
                if t_s - self._settled_since >= SETTLE_HOLD_S:
                    self.phase, self._t0 = Phase.RUN, t_s
                    return self._run(est, t_s, False)
            else:
                self._settled_since = None
            if t > self._approach_T + self.approach_timeout_s:
                self.phase = Phase.HOLD
                self.hold = ref
                return Step(ref, Phase.HOLD, False, False, 0, failed=(
                    f"did not settle at the start within {self.approach_timeout_s:g} s "
                    f"(error {e:.2f} m, speed {v:.2f} m/s; tolerance {self.settle_tol_m:g})"))
        return Step(ref, Phase.APPROACH, False, False, 0)

    def _run(self, est, t_s: float, saturated: bool) -> Step:
        if self._t0 == math.inf:
            self._t0 = t_s
        t = elapsed_s(t_s, self._t0)
        traj = self.trajectory
        ref = traj.sample(t)
        if t > traj.duration_s + 1e-9:
            self.phase = Phase.HOLD
            self.hold = traj.sample(traj.duration_s)
            return Step(self.hold, Phase.HOLD, False, False, 100, finished=self.metrics.result())
        self.metrics.add(t, self._dt(t), est.pos_ned_m, ref, est.q_wxyz, saturated)
        return Step(ref, Phase.RUN, True, False, int(100 * t / traj.duration_s))

    def _dt(self, t: float) -> float:
        last, self._last_t = getattr(self, "_last_t", None), t
        return 0.0 if last is None or t <= last else t - last
