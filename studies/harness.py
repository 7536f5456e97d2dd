"""Pure simulation harness: an offboard law flying the plant's physics through its firmware.

Reproduces what the plant process does in lockstep with an offboard peer
(docs/architecture.md, "One simulation step"), without sockets:

- physics: sitl_plant.physics.dynamics.step_n at 1 kHz (RK4, C accelerator) on
  ``scenario.apply_mismatch(airframe)``; the scenario is sampled once per integrated chunk and
  held over it, with the scenario clock at 0 at the start of each run (as after a reset);
- firmware: sitl_plant.firmware.control.cascade.Cascade.for_airframe(airframe) every 4 ms
  (250 Hz), holding the last offboard setpoint: attitude mode -> cascade.update_attitude(q_sp,
  thrust_norm, yaw_rate_ff, state, 0.004); torque mode -> cascade.update_torque(torque_norm,
  thrust_norm); the motor command is held between firmware ticks;
- offboard: controller.update(estimate, reference, dt) every 1 / control_rate_hz s; the estimate
  is the true state (ODOMETRY without noise), normalised with the *model* airframe as the offboard
  node does: thrust_norm = F / max_total_thrust_n, torque_norm_i = tau_i / max_torque_frd_nm[i].

Cost: plain floats in the loop (no numpy); a 10 s run at 100 Hz control is about 3 500 physics
chunks (C RK4), 2 500 cascade ticks and 1 000 law updates: 0.1-0.2 s of one core here, i.e.
~50-100x real time (``python -m studies.report_seed000`` prints the wall time of its 104 trials:
12.5 s).

``run_campaign`` repeats a run for ILC: the same initial state and a freshly loaded scenario
(same seed) every iteration, one controller whose learner persists between iterations.
"""
from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple, Sequence

from sitl_plant.environment import load_scenario
from sitl_plant.firmware.control.cascade import Cascade
from mavcore.model.airframe import GRAVITY_M_S2, load_airframe
from sitl_plant.physics.dynamics import step_n
from mavcore.model.rotation import q_angle_between
from mavcore.model.state import VehicleState

from offboard.controllers.base import (AttitudeCommand, ReferenceSample, TorqueCommand,
                                       VehicleEstimate)
from mavcore.model.control_math import thrust_vector_attitude

PHYSICS_DT_MS = 1
FIRMWARE_PERIOD_MS = 4          # 250 Hz, the plant's --control-rate-hz default
DIVERGED_POS_ERR_M = 50.0       # a run is stopped (and marked diverged) beyond this error


class SimResult(NamedTuple):
    """One run, sampled at every offboard update (control_rate_hz)."""

    controller: str
    mode: str
    scenario: str
    t_s: tuple[float, ...]
    pos_ned_m: tuple[tuple[float, float, float], ...]
    ref_pos_ned_m: tuple[tuple[float, float, float], ...]
    q_wxyz: tuple[tuple[float, float, float, float], ...]
    att_err_rad: tuple[float, ...]          # angle to the reference's flat-output attitude
    thrust_n: tuple[float, ...]
    torque_frd_nm: tuple[tuple[float, float, float], ...]   # torque the firmware requested
    rmse_pos_m: float
    rmse_att_rad: float
    max_pos_err_m: float
    effort_thrust_rms_n: float              # RMS of (commanded thrust - model weight)
    effort_torque_rms_nm: float             # RMS of |requested torque|
    diverged: bool


class CampaignResult(NamedTuple):
    runs: tuple[SimResult, ...]
    reports: tuple[Any, ...]                # LearnerReport per iteration (None without learner)

    @property
    def rmse_pos_m(self) -> tuple[float, ...]:
        return tuple(r.rmse_pos_m for r in self.runs)


class FunctionTrajectory:
    """Reference from a smooth position function p(t) (NED, m) and yaw(t) (rad).

    Derivatives by central differences of step h_s (O(h^2)); for tests and benchmarks where an
    analytic trajectory from mavcore.model.trajectories is not needed.
    """

    def __init__(self, pos_ned_fn: Callable[[float], Sequence[float]],
                 yaw_fn: Callable[[float], float] = lambda t: 0.0, h_s: float = 1e-2) -> None:
        self._p, self._yaw, self._h = pos_ned_fn, yaw_fn, h_s

    def sample(self, t_s: float) -> ReferenceSample:
        h = self._h
        pts = [tuple(self._p(t_s + k * h)) for k in (-2, -1, 0, 1, 2)]

        def d(c: tuple[float, ...]) -> tuple[float, float, float, float]:
            m2, m1, z, p1, p2 = c
            return ((p1 - m1) / (2 * h), (p1 - 2 * z + m1) / h ** 2,
                    (p2 - 2 * p1 + 2 * m1 - m2) / (2 * h ** 3),
                    (p2 - 4 * p1 + 6 * z - 4 * m1 + m2) / h ** 4)

        ders = [d(tuple(p[i] for p in pts)) for i in range(3)]
        ys = [self._yaw(t_s + k * h) for k in (-1, 0, 1)]
        return ReferenceSample(t_s, pts[2], *(tuple(ders[i][j] for i in range(3))
                                              for j in range(4)),
                               ys[1], (ys[2] - ys[0]) / (2 * h), (ys[2] - 2 * ys[1] + ys[0]) / h ** 2)


def _sampler(trajectory: Any) -> Callable[[float], ReferenceSample]:
    return trajectory.sample if hasattr(trajectory, "sample") else trajectory


def initial_state(ref0: ReferenceSample, airframe: Any, start_at_reference: bool) -> VehicleState:
    """At the reference's position, velocity and heading (level, rotors at hover speed), or at
    rest there (start_at_reference False: only the velocity differs)."""
    w = airframe.hover_rotor_rad_s
    s = VehicleState.at_rest(tuple(ref0.pos_ned_m), ref0.yaw_rad, (w, w, w, w))
    return s._replace(vel_ned_m_s=tuple(ref0.vel_ned_m_s)) if start_at_reference else s


def _flat_attitude(ref: ReferenceSample):
    a = ref.acc_ned_m_s2
    return thrust_vector_attitude((a[0], a[1], a[2] - GRAVITY_M_S2), ref.yaw_rad, math.pi / 2)


def simulate(controller: Any, trajectory: Any, airframe_name: str, scenario_name: str,
             seed: int, duration_s: float, control_rate_hz: float = 100.0,
             model_airframe: Any = None, start_at_reference: bool = True,
             state0: VehicleState | None = None) -> SimResult:
    """Fly controller on airframe_name in scenario_name (seed) for duration_s seconds.

    trajectory: an object with sample(t_s) -> ReferenceSample, or such a callable.
    model_airframe: the offboard's model (normalisation); default the unscaled airframe file.
    """
    airframe = load_airframe(airframe_name)
    model = model_airframe if model_airframe is not None else airframe
    scenario = load_scenario(scenario_name, seed)
    plant = scenario.apply_mismatch(airframe)
    cascade = Cascade.for_airframe(airframe)
    ref_at = _sampler(trajectory)
    state = state0 if state0 is not None else initial_state(ref_at(0.0), airframe,
                                                            start_at_reference)
    f_max, tau_max = model.max_total_thrust_n, model.max_torque_frd_nm
    weight = model.mass_kg * GRAVITY_M_S2
    off_ms = max(1, int(round(1000.0 / control_rate_hz)))
    total_ms = int(round(duration_s * 1000.0))
    dt = PHYSICS_DT_MS * 1e-3
    rec: dict[str, list] = {k: [] for k in ("t", "p", "r", "q", "a", "f", "tau")}
    sq_pos = sq_att = sq_f = sq_tau = 0.0
    max_err, diverged = 0.0, False
    cmd: AttitudeCommand | TorqueCommand | None = None
    motor = (0.0, 0.0, 0.0, 0.0)
    ms = 0
    while ms < total_ms:
        if ms % off_ms == 0:
            t = ms * 1e-3
            ref = ref_at(t)
            est = VehicleEstimate(t, state.pos_ned_m, state.vel_ned_m_s, state.q_wxyz,
                                  state.omega_frd_rad_s)
            cmd = controller.update(est, ref, off_ms * 1e-3)
            p, rp = state.pos_ned_m, ref.pos_ned_m
            err = math.sqrt((p[0] - rp[0]) ** 2 + (p[1] - rp[1]) ** 2 + (p[2] - rp[2]) ** 2)
            att = q_angle_between(state.q_wxyz, _flat_attitude(ref))
            if not err < DIVERGED_POS_ERR_M:
                diverged = True
                break
            tau = cascade.status.torque_norm_frd if ms else (0.0, 0.0, 0.0)
            tau = tuple(tau[i] * tau_max[i] for i in range(3))
            rec["t"].append(t), rec["p"].append(p), rec["r"].append(tuple(rp))
            rec["q"].append(state.q_wxyz), rec["a"].append(att), rec["f"].append(cmd.thrust_n)
            rec["tau"].append(tau)
            sq_pos += err * err
            sq_att += att * att
            sq_f += (cmd.thrust_n - weight) ** 2
            sq_tau += tau[0] ** 2 + tau[1] ** 2 + tau[2] ** 2
            max_err = max(max_err, err)
        if ms % FIRMWARE_PERIOD_MS == 0:
            thrust_norm = cmd.thrust_n / f_max
            if isinstance(cmd, TorqueCommand):
                tn = cmd.torque_frd_nm
                motor = cascade.update_torque((tn[0] / tau_max[0], tn[1] / tau_max[1],
                                               tn[2] / tau_max[2]), thrust_norm)
            else:
                motor = cascade.update_attitude(cmd.q_sp_wxyz, thrust_norm,
                                                cmd.yaw_rate_ff_rad_s, state,
                                                FIRMWARE_PERIOD_MS * 1e-3)
        nxt = min(total_ms, (ms // off_ms + 1) * off_ms,
                  (ms // FIRMWARE_PERIOD_MS + 1) * FIRMWARE_PERIOD_MS)
        n = nxt - ms
        ext = scenario.sample(ms * 1e-3, n * dt, state)
        state = step_n(state, motor, dt, n, plant, ext)
        ms = nxt
    k = max(1, len(rec["t"]))
    inf = math.inf
    return SimResult(
        getattr(controller, "name", type(controller).__name__),
        getattr(controller, "mode", "?"), scenario_name, tuple(rec["t"]), tuple(rec["p"]),
        tuple(rec["r"]), tuple(rec["q"]), tuple(rec["a"]), tuple(rec["f"]), tuple(rec["tau"]),
        inf if diverged else math.sqrt(sq_pos / k), inf if diverged else math.sqrt(sq_att / k),
        inf if diverged else max_err, math.sqrt(sq_f / k), math.sqrt(sq_tau / k), diverged)


def run_campaign(controller_factory: Callable[[], Any], trajectory: Any, airframe_name: str,
                 scenario_name: str, seed: int, duration_s: float, iterations: int,
                 control_rate_hz: float = 100.0, model_airframe: Any = None,
                 start_at_reference: bool = True) -> CampaignResult:
    """iterations runs of one controller (built once by controller_factory()).

    Before each run: controller.reset() (feedback state), controller.begin_iteration(k) if it
    learns; after it: controller.end_iteration() -> LearnerReport. Every run starts from the
    same state and re-seeds the scenario, so the disturbance repeats exactly.
    """
    ctrl = controller_factory()
    learns = hasattr(ctrl, "begin_iteration")
    state0 = initial_state(_sampler(trajectory)(0.0), load_airframe(airframe_name),
                           start_at_reference)
    runs, reports = [], []
    for k in range(iterations):
        ctrl.reset()
        if learns:
            ctrl.begin_iteration(k)
        runs.append(simulate(ctrl, trajectory, airframe_name, scenario_name, seed, duration_s,
                             control_rate_hz, model_airframe, start_at_reference, state0))
        reports.append(ctrl.end_iteration() if learns else None)
    return CampaignResult(tuple(runs), tuple(reports))


__all__ = ["simulate", "run_campaign", "SimResult", "CampaignResult", "FunctionTrajectory",
           "initial_state"]
