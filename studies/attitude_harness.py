"""Pure attitude harness (seed 002 tests): step and sinusoid attitude commands while hovering.

Source of the tests: 002_012cba0d8ba4afb8.txt, "simulation validation": step changes and
sinusoidal attitude references, a 0.5 N m step gust, a 0.2 rad roll bias fault at t = 10 s;
metrics of Table 4 (settling time, overshoot, IAE). 002 gives neither step size, sinusoid, run
length nor settling band: ours are ``STEP_RAD`` 0.2 rad at t = 1 s, 0.2 rad at 0.5 Hz, 15 s, 2 %
band, recorded in docs/controllers/results-seed002.md.

The loop is studies/harness.py's (physics 1 kHz RK4 on ``scenario.apply_mismatch(airframe)``, the
plant's Cascade at 250 Hz holding the last setpoint, torque mode through
``cascade.update_torque(torque / max_torque, thrust / max_thrust)``, i.e. the plant's mixer), with
the law called through ``update_attitude(est, att_ref, dt)`` at ``control_rate_hz`` and thrust =
weight. Faults (Scenario.faults, data only in the plant) are applied here to the estimate the law
sees: a "roll" "bias" fault of 0.2 makes the measured roll = true roll + 0.2 from time_s on.

actuators="ideal" (explicitly labelled, not the plant): the mixer gets zero torque (rotors at
hover thrust) and the law's torque is applied directly to the rigid body as an external body
torque (ExternalInput.torque_frd_nm), so there is neither mixer saturation nor rotor lag; the
law's own clamp (002's +-5 N m, ``PAPER_TORQUE_MAX_NM``) is the only limit. The plant is untouched.
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple, Sequence

from sitl_plant.environment import load_scenario
from sitl_plant.environment.scenario import Fault
from sitl_plant.firmware.control.cascade import Cascade
from mavcore.model.airframe import GRAVITY_M_S2, load_airframe
from sitl_plant.physics.dynamics import step_n
from mavcore.model.state import VehicleState

from mavcore.model.trajectories.attitude import STEP_RAD, STEP_T_S, SINE_HZ, AttitudeReference, AttitudeTest  # noqa: F401
from offboard.controllers.base import TorqueCommand, VehicleEstimate
from offboard.metrics import AxisMetrics, axis_metrics
from mavcore.model.rotation import q_from_euler, q_to_euler
from studies.harness import FIRMWARE_PERIOD_MS, PHYSICS_DT_MS

DIVERGED_RAD = 1.5
CHANNELS = ("roll", "pitch", "yaw")
# name -> (physics scenario, take its faults from): 002's three conditions
CONDITIONS = {"calm": ("calm", None), "gust": ("seed002_gust", None),
              "fault": ("calm", "seed002_gust"), "gust_fault": ("seed002_gust", "seed002_gust")}


class AttitudeResult(NamedTuple):
    """One run sampled at every law update. Errors are true angle - reference (rad)."""

    controller: str
    condition: str
    test: AttitudeTest
    actuators: str
    t_s: tuple[float, ...]
    euler_true_rad: tuple[tuple[float, float, float], ...]
    euler_meas_rad: tuple[tuple[float, float, float], ...]
    euler_ref_rad: tuple[tuple[float, float, float], ...]
    torque_cmd_frd_nm: tuple[tuple[float, float, float], ...]
    d_hat_frd_nm: tuple[tuple[float, float, float], ...]
    axes: tuple[AxisMetrics, AxisMetrics, AxisMetrics]
    diverged: bool

    def error(self, axis: int) -> list[float]:
        return [_wrap(a[axis] - r[axis]) for a, r in zip(self.euler_true_rad, self.euler_ref_rad)]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def apply_faults(euler_rad: tuple[float, float, float], t_s: float,
                 faults: Sequence[Fault]) -> tuple[float, float, float]:
    """Measured Euler angles under the faults active at t_s (channels roll/pitch/yaw)."""
    out = list(euler_rad)
    for f in faults:
        if f.channel not in CHANNELS:
            raise ValueError(f"attitude harness: fault channel {f.channel!r} not in {CHANNELS}")
        if not f.time_s <= t_s < f.time_s + f.duration_s:
            continue
        i = CHANNELS.index(f.channel)
        if f.type == "bias":
            out[i] += f.value
        elif f.type == "drift":
            out[i] += f.value * (t_s - f.time_s)
        elif f.type == "scale":
            out[i] *= f.value
        elif f.type == "stuck":
            out[i] = f.value
        else:
            raise ValueError(f"attitude harness: unknown fault type {f.type!r}")
    return (out[0], out[1], out[2])


def recovery_time_s(res: AttitudeResult, axis: int, t_event_s: float, tol_rad: float) -> float:
    """Time after t_event_s from which |true error| of axis stays below tol_rad to the end
    (inf if it is above tol_rad at the end of the run)."""
    err = res.error(axis)
    if abs(err[-1]) > tol_rad:
        return math.inf
    last = max((tk for tk, e in zip(res.t_s, err) if tk >= t_event_s and abs(e) > tol_rad),
               default=t_event_s)
    return last - t_event_s


def simulate_attitude(controller: Any, test: AttitudeTest, condition: str = "calm",
                      duration_s: float = 15.0, airframe_name: str = "seed002", seed: int = 0,
                      control_rate_hz: float = 250.0, actuators: str = "mixer",
                      altitude_m: float = 2000.0) -> AttitudeResult:
    """Hover at altitude_m, fly test with controller.update_attitude under condition
    (CONDITIONS: calm, gust, fault, gust_fault) for duration_s; metrics from test.t0_s on."""
    if actuators not in ("mixer", "ideal"):
        raise ValueError("actuators must be 'mixer' or 'ideal'")
    phys_name, fault_src = CONDITIONS[condition]
    airframe = load_airframe(airframe_name)
    scenario = load_scenario(phys_name, seed)
    faults = load_scenario(fault_src, seed).faults if fault_src else ()
    plant = scenario.apply_mismatch(airframe)
    cascade = Cascade.for_airframe(airframe)
    f_max, tau_max = airframe.max_total_thrust_n, airframe.max_torque_frd_nm
    weight = airframe.mass_kg * GRAVITY_M_S2
    w = airframe.hover_rotor_rad_s
    state = VehicleState.at_rest((0.0, 0.0, -altitude_m), 0.0, (w, w, w, w))
    off_ms = max(1, int(round(1000.0 / control_rate_hz)))
    total_ms = int(round(duration_s * 1000.0))
    rec: dict[str, list] = {k: [] for k in ("t", "true", "meas", "ref", "tau", "d")}
    cmd = TorqueCommand(weight, (0.0, 0.0, 0.0))
    motor, diverged, ms = (0.0, 0.0, 0.0, 0.0), False, 0
    while ms < total_ms:
        if ms % off_ms == 0:
            t = ms * 1e-3
            true = q_to_euler(state.q_wxyz)
            meas = apply_faults(true, t, faults) if faults else true
            est = VehicleEstimate(t, state.pos_ned_m, state.vel_ned_m_s,
                                  q_from_euler(*meas) if faults else state.q_wxyz,
                                  state.omega_frd_rad_s)
            ref = test.reference(t, weight)
            cmd = controller.update_attitude(est, ref, off_ms * 1e-3)
            rec["t"].append(t), rec["true"].append(true), rec["meas"].append(meas)
            rec["ref"].append(ref.euler_rad), rec["tau"].append(cmd.torque_frd_nm)
            rec["d"].append(tuple(getattr(controller, "d_hat_frd_nm", (0.0, 0.0, 0.0))))
            if not all(abs(_wrap(true[i] - ref.euler_rad[i])) < DIVERGED_RAD for i in range(3)):
                diverged = True
                break
        if ms % FIRMWARE_PERIOD_MS == 0:
            tn = cmd.torque_frd_nm if actuators == "mixer" else (0.0, 0.0, 0.0)
            motor = cascade.update_torque((tn[0] / tau_max[0], tn[1] / tau_max[1],
                                           tn[2] / tau_max[2]), cmd.thrust_n / f_max)
        nxt = min(total_ms, (ms // off_ms + 1) * off_ms,
                  (ms // FIRMWARE_PERIOD_MS + 1) * FIRMWARE_PERIOD_MS)
        n = nxt - ms
        ext = scenario.sample(ms * 1e-3, n * PHYSICS_DT_MS * 1e-3, state)
        if actuators == "ideal":
            et, ct = ext.torque_frd_nm, cmd.torque_frd_nm
            ext = ext._replace(torque_frd_nm=(et[0] + ct[0], et[1] + ct[1], et[2] + ct[2]))
        state = step_n(state, motor, PHYSICS_DT_MS * 1e-3, n, plant, ext)
        ms = nxt
    t_s = tuple(rec["t"])
    res = AttitudeResult(getattr(controller, "name", type(controller).__name__), condition, test,
                         actuators, t_s, tuple(rec["true"]), tuple(rec["meas"]),
                         tuple(rec["ref"]), tuple(rec["tau"]), tuple(rec["d"]),
                         (), diverged)   # type: ignore[arg-type]
    axes = tuple(axis_metrics(t_s, res.error(i), [x[i] for x in rec["tau"]], test.t0_s,
                              math.inf, test.amplitude_rad
                              if (test.kind == "step" and i == test.axis) else None)
                 for i in range(3))
    return res._replace(axes=axes)


__all__ = ["AttitudeTest", "AttitudeResult", "AxisMetrics", "simulate_attitude", "axis_metrics",
           "apply_faults", "recovery_time_s", "CONDITIONS", "CHANNELS", "STEP_RAD", "STEP_T_S",
           "SINE_HZ", "SETTLE_BAND"]
