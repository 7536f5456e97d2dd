"""Pure attitude harness (seed 002 tests): step and sinusoid attitude commands while hovering.

Source of the tests: 002_012cba0d8ba4afb8.txt, "simulation validation": step changes and
sinusoidal attitude references, a 0.5 N m step gust, a 0.2 rad roll bias fault at t = 10 s;
metrics of Table 4 (settling time, overshoot, IAE). 002 gives neither step size, sinusoid, run
length nor settling band: ours are ``STEP_RAD`` 0.2 rad at t = 1 s, 0.2 rad at 0.5 Hz, 15 s, 2 %
band, recorded in docs/controllers/results-seed002.md.

The loop is the plant's (sitl_plant.closed_loop.ClosedLoop, flown as studies/harness.py does:
physics 1 kHz RK4 on ``scenario.apply_mismatch(airframe)``, the firmware at 250 Hz holding the last
setpoint, torque mode as TorqueSetpoint(torque / max_torque, thrust / max_thrust), i.e. the
plant's mixer), with the law called through ``update_attitude(est, att_ref, dt)`` at
``control_rate_hz`` and thrust = weight. Faults are the plant's (sitl_plant/firmware/sensors.py,
the one implementation), scheduled from the condition's fault scenario at the run's start: a
"roll" "bias" fault of 0.2 rotates the firmware's attitude estimate, which the law flies on, by
0.2 rad about body x from time_s on (measured roll = true roll + 0.2 for these ZYX angles).

actuators="ideal" (explicitly labelled, not the plant): the mixer gets zero torque (rotors at
hover thrust) and the law's torque is applied directly to the rigid body as an external body
torque (ExternalInput.torque_frd_nm, added to the environment's), so there is neither mixer
saturation nor rotor lag; the law's own clamp (002's +-5 N m, ``PAPER_TORQUE_MAX_NM``) is the only
limit. The plant is untouched.
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

from mavcore.model.airframe import GRAVITY_M_S2, load_airframe
from mavcore.model.state import VehicleState
from mavcore.model.trajectories.attitude import SINE_HZ, STEP_RAD, STEP_T_S, AttitudeTest  # noqa: F401
from offboard.controllers.base import VehicleEstimate
from mavcore.model.rotation import q_to_euler
from offboard.metrics import SETTLE_BAND, AxisMetrics, axis_metrics
from sitl_plant.environment import load_scenario
from studies.harness import closed_loop, firmware_setpoint

DIVERGED_RAD = 1.5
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


class _LawTorque:
    """actuators="ideal": the scenario's environment plus the law's torque (body FRD, N m) as an
    external torque on the rigid body; the rest of the Scenario interface is the scenario's."""

    is_empty = False

    def __init__(self, scenario: Any) -> None:
        self._scenario = scenario
        self.faults = scenario.faults
        self.torque_frd_nm = (0.0, 0.0, 0.0)

    def apply_mismatch(self, airframe: Any) -> Any:
        return self._scenario.apply_mismatch(airframe)

    def reset(self, seed: int | None = None) -> None:
        self._scenario.reset(seed)

    def sample(self, t_s: float, dt_s: float, state: VehicleState):
        ext = self._scenario.sample(t_s, dt_s, state)
        et, ct = ext.torque_frd_nm, self.torque_frd_nm
        return ext._replace(torque_frd_nm=(et[0] + ct[0], et[1] + ct[1], et[2] + ct[2]))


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
    env = _LawTorque(scenario) if actuators == "ideal" else scenario
    loop = closed_loop(airframe, env, seed)
    f_max, tau_max = airframe.max_total_thrust_n, airframe.max_torque_frd_nm
    weight = airframe.mass_kg * GRAVITY_M_S2
    w = airframe.hover_rotor_rad_s
    loop.restart(VehicleState.at_rest((0.0, 0.0, -altitude_m), 0.0, (w, w, w, w)),
                 load_scenario(fault_src, seed).faults if fault_src else ())
    off_ms = max(1, int(round(1000.0 / control_rate_hz)))
    total_ms = int(round(duration_s * 1000.0))
    rec: dict[str, list] = {k: [] for k in ("t", "true", "meas", "ref", "tau", "d")}
    diverged, ms = False, 0
    while ms < total_ms:
        t = ms * 1e-3
        s, e = loop.state, loop.est
        true = q_to_euler(s.q_wxyz)
        meas = true if e is s else q_to_euler(e.q_wxyz)   # e is s: no sensor fault active
        est = VehicleEstimate(t, e.pos_ned_m, e.vel_ned_m_s, e.q_wxyz, e.omega_frd_rad_s)
        ref = test.reference(t, weight)
        cmd = controller.update_attitude(est, ref, off_ms * 1e-3)
        rec["t"].append(t), rec["true"].append(true), rec["meas"].append(meas)
        rec["ref"].append(ref.euler_rad), rec["tau"].append(cmd.torque_frd_nm)
        rec["d"].append(tuple(getattr(controller, "d_hat_frd_nm", (0.0, 0.0, 0.0))))
        if not all(abs(_wrap(true[i] - ref.euler_rad[i])) < DIVERGED_RAD for i in range(3)):
            diverged = True
            break
        if actuators == "ideal":   # the torque goes to the rigid body, not to the mixer
            env.torque_frd_nm, cmd = cmd.torque_frd_nm, cmd._replace(torque_frd_nm=(0.0, 0.0, 0.0))
        nxt = min(total_ms, ms + off_ms)
        loop.fly_period(firmware_setpoint(cmd, f_max, tau_max), loop.reset_us + nxt * 1000,
                        first=not ms)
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
           "recovery_time_s", "CONDITIONS", "STEP_RAD", "STEP_T_S",
           "SINE_HZ", "SETTLE_BAND"]
