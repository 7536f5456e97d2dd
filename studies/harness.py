"""Pure simulation harness: an offboard law flying the plant's closed loop, without a link.

The loop is the plant's own (sitl_plant.closed_loop.ClosedLoop, docs/closed-loop.md): physics at
1 kHz (RK4, C accelerator) on ``scenario.apply_mismatch(airframe)`` with the scenario sampled once
per chunk and its clock at 0 at the start of each run (``ClosedLoop.restart``, as after the
plant's reset), and the firmware every 4 ms (250 Hz: commander, onboard cascade, sensor faults,
battery, IMU) holding the last offboard setpoint. The harness plays the offboard node in
lockstep, without the link:

- the vehicle is armed and switched to OFFBOARD at the start (``ClosedLoop.fly_offboard``);
- every 1 / control_rate_hz s: controller.update(estimate, reference, dt) on the firmware's
  estimate (what ODOMETRY carries: the true state unless a sensor fault is active, in float64
  instead of the wire's float32), then its command as the setpoint the node would send,
  normalised with the *model* airframe: thrust_norm = F / max_total_thrust_n, attitude mode ->
  AttitudeSetpoint(q_sp, thrust_norm, yaw_rate_ff), torque mode -> TorqueSetpoint(tau_i /
  max_torque_frd_nm[i], thrust_norm); then ``advance_to`` the next offboard tick.

The law starts at the restart itself; over the link it starts one control period later
(docs/closed-loop.md, "Harness and link"). Metrics use the true state.

Cost: plain floats in the loop (no numpy); a 10 s run at 100 Hz control is about 3 500 physics
chunks (C RK4), 2 500 firmware ticks and 1 000 law updates: 0.1-0.2 s of one core here, i.e.
~50-100x real time (``python -m studies.report_seed000`` prints the wall time of its trials).

``run_campaign`` repeats a run for ILC: the same initial state and a freshly loaded scenario
(same seed) every iteration, one controller whose learner persists between iterations.
"""
from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple, Sequence

from mavcore.model.airframe import GRAVITY_M_S2, load_airframe
from mavcore.model.rotation import q_angle_between
from mavcore.model.state import VehicleState
from sitl_plant.closed_loop import ClosedLoop, accelerating, start_state
from sitl_plant.environment import load_scenario
from sitl_plant.firmware.setpoints import AttitudeSetpoint, TorqueSetpoint

from offboard.controllers.base import (AttitudeCommand, LearningController, ReferenceSample,
                                       TorqueCommand, VehicleEstimate)
from mavcore.model.control_math import thrust_vector_attitude

PHYSICS_RATE_HZ = 1000.0        # the plant's --physics-rate-hz default
FIRMWARE_RATE_HZ = 250.0        # the plant's --control-rate-hz default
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


def plant_reset_state(ref0: ReferenceSample, model: Any) -> VehicleState:
    """The state a trial starts from over the link (the offboard node's "sim" reset): the
    plant's reset (31010) to the reference's position, heading and velocity, then, if the
    reference accelerates at t = 0, its tilt into that acceleration (31013; kept level where
    the plant denies it). model: the physics airframe (scenario.apply_mismatch(airframe))."""
    state = start_state(model, tuple(ref0.pos_ned_m), ref0.yaw_rad, tuple(ref0.vel_ned_m_s))
    tilted = accelerating(model, state, ref0.acc_ned_m_s2) if any(ref0.acc_ned_m_s2) else None
    return tilted if tilted is not None else state


def _flat_attitude(ref: ReferenceSample):
    a = ref.acc_ned_m_s2
    return thrust_vector_attitude((a[0], a[1], a[2] - GRAVITY_M_S2), ref.yaw_rad, math.pi / 2)


def firmware_setpoint(cmd: AttitudeCommand | TorqueCommand, max_thrust_n: float,
                      max_torque_frd_nm) -> AttitudeSetpoint | TorqueSetpoint:
    """The setpoint the offboard node sends for a law's command, normalised with its model:
    thrust by max_thrust_n (N), torques per axis by max_torque_frd_nm (N m, FRD)."""
    thrust_norm = cmd.thrust_n / max_thrust_n
    if isinstance(cmd, TorqueCommand):
        tn, tm = cmd.torque_frd_nm, max_torque_frd_nm
        return TorqueSetpoint((tn[0] / tm[0], tn[1] / tm[1], tn[2] / tm[2]), thrust_norm)
    return AttitudeSetpoint(cmd.q_sp_wxyz, thrust_norm, cmd.yaw_rate_ff_rad_s)


def closed_loop(airframe: Any, scenario: Any, seed: int) -> ClosedLoop:
    """The plant's loop at its default rates for airframe (an Airframe) and scenario."""
    return ClosedLoop(airframe, scenario, seed=seed, physics_rate_hz=PHYSICS_RATE_HZ,
                      control_rate_hz=FIRMWARE_RATE_HZ)


def simulate(controller: Any, trajectory: Any, airframe_name: str, scenario_name: str,
             seed: int, duration_s: float, control_rate_hz: float = 100.0,
             model_airframe: Any = None, start_at_reference: bool = True,
             state0: VehicleState | None = None) -> SimResult:
    """Fly controller on airframe_name in scenario_name (seed) for duration_s seconds.

    trajectory: an object with sample(t_s) -> ReferenceSample, or such a callable.
    model_airframe: the offboard's model (normalisation); default the unscaled airframe file.
    state0: the state at t = 0 (default initial_state(reference at 0, start_at_reference)).
    """
    airframe = load_airframe(airframe_name)
    model = model_airframe if model_airframe is not None else airframe
    loop = closed_loop(airframe, load_scenario(scenario_name, seed), seed)
    cascade = loop.onboard.cascade
    ref_at = _sampler(trajectory)
    loop.restart(state0 if state0 is not None else initial_state(ref_at(0.0), airframe,
                                                                 start_at_reference))
    f_max, tau_max = model.max_total_thrust_n, model.max_torque_frd_nm
    weight = model.mass_kg * GRAVITY_M_S2
    off_ms = max(1, int(round(1000.0 / control_rate_hz)))
    total_ms = int(round(duration_s * 1000.0))
    rec: dict[str, list] = {k: [] for k in ("t", "p", "r", "q", "a", "f", "tau")}
    sq_pos = sq_att = sq_f = sq_tau = 0.0
    max_err, diverged = 0.0, False
    ms = 0
    while ms < total_ms:
        t = ms * 1e-3
        ref = ref_at(t)
        s, e = loop.state, loop.est
        cmd = controller.update(VehicleEstimate(t, e.pos_ned_m, e.vel_ned_m_s, e.q_wxyz,
                                                e.omega_frd_rad_s), ref, off_ms * 1e-3)
        p, rp = s.pos_ned_m, ref.pos_ned_m
        err = math.sqrt((p[0] - rp[0]) ** 2 + (p[1] - rp[1]) ** 2 + (p[2] - rp[2]) ** 2)
        att = q_angle_between(s.q_wxyz, _flat_attitude(ref))
        if not err < DIVERGED_POS_ERR_M:
            diverged = True
            break
        tau = cascade.status.torque_norm_frd if ms else (0.0, 0.0, 0.0)
        tau = tuple(tau[i] * tau_max[i] for i in range(3))
        rec["t"].append(t), rec["p"].append(p), rec["r"].append(tuple(rp))
        rec["q"].append(s.q_wxyz), rec["a"].append(att), rec["f"].append(cmd.thrust_n)
        rec["tau"].append(tau)
        sq_pos += err * err
        sq_att += att * att
        sq_f += (cmd.thrust_n - weight) ** 2
        sq_tau += tau[0] ** 2 + tau[1] ** 2 + tau[2] ** 2
        max_err = max(max_err, err)
        nxt = min(total_ms, ms + off_ms)
        loop.fly_period(firmware_setpoint(cmd, f_max, tau_max), loop.reset_us + nxt * 1000,
                        first=not ms)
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
                 start_at_reference: bool = True,
                 state0: VehicleState | None = None) -> CampaignResult:
    """iterations runs of one controller (built once by controller_factory()).

    Before each run: controller.reset() (feedback state), controller.begin_iteration(k) if it
    learns; after it: controller.end_iteration() -> LearnerReport. Every run starts from the
    same state (state0, default initial_state(reference at 0, start_at_reference)) and
    re-seeds the scenario, so the disturbance repeats exactly.
    """
    ctrl = controller_factory()
    learns = isinstance(ctrl, LearningController)   # any object: tests pass their own
    if state0 is None:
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
           "initial_state", "plant_reset_state", "firmware_setpoint", "closed_loop"]
