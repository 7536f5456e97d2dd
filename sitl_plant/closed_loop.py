"""The closed loop: plant physics + environment + onboard firmware, stepped without I/O.

One object steps everything the simulated vehicle is, in sim time (integer µs): the physics
(``physics.dynamics.step_n``, RK4 with the C accelerator) on ``scenario.apply_mismatch(airframe)``,
the environment (``Scenario.sample``), and the PX4-like firmware: commander, navigator, the onboard
cascade (``firmware.onboard``), sensor and actuator faults (``firmware.sensors``, the one
implementation), battery and IMU. Inputs come in through method calls (``offboard_setpoint``,
``restart``, the commander's own API); nothing here sends, receives or opens anything.

Users:
- the plant process (``sitl_plant.simulator.Plant``) is a ClosedLoop with its two MAVLink links,
  receiver, telemetry and lockstep around it;
- the pure harnesses (``studies.harness``, ``studies.attitude_harness``) and the benchmarks fly an
  offboard law through it in-process, as a lockstep peer would over the link.

``advance_to`` is per-period hot code (docs/closed-loop.md): keep it free of per-step lookups.
"""
from __future__ import annotations

import logging
import math
import struct
from typing import IO, Any

from mavcore.geo import BatteryState, battery_step
from mavcore.model import rotation as Q
from pymavlink.dialects.v20 import common as mavlink

from mavcore.model.airframe import GRAVITY_M_S2, Airframe
from mavcore.model.control_math import bodyz_to_attitude
from mavcore.model.payload import PayloadParams, PayloadState
from mavcore.model.rotation import yaw_of
from mavcore.model.state import NO_EXTERNAL, ZERO3, VehicleState
from mavcore.params.store import ParamStore
from sitl_plant.firmware.paramdefs import PLANT_PARAMS
from mavcore.px4_mode import Mode
from sitl_plant.firmware import commander as C
from sitl_plant.firmware.commander import Commander, VehicleView
from sitl_plant.firmware.flight_tasks.follow_target import FollowTarget
from sitl_plant.firmware.flight_tasks.orbit import Orbit
from sitl_plant.firmware.manual_control import ManualFlight, ManualInput, RcChannels, yaw_rate
from sitl_plant.firmware.navigator import Navigator
from sitl_plant.firmware.onboard import Onboard
from sitl_plant.firmware.sensors import SensorFaults
from sitl_plant.firmware.setpoints import AttitudeSetpoint, Setpoint, TrajectorySetpoint
from sitl_plant.physics import payload as payload_physics
from sitl_plant.physics.dynamics import step_n

log = logging.getLogger("sitl_plant")

STATE_LOG_RECORD = struct.Struct("<q17d")
# the modes whose setpoints come from a flight task of their own rather than the navigator
TASK_MODES = frozenset({Mode.POSCTL, Mode.ALTCTL, Mode.STABILIZED, Mode.MANUAL, Mode.ACRO,
                        Mode.ORBIT, Mode.AUTO_FOLLOW_TARGET})
CENTRED = ManualInput(throttle=0.0)   # the sticks a lost input is replaced with
ON_GROUND_DOWN_M = -0.05      # above this (NED down) the vehicle is on the ground


def _sensor_reason(bits: int) -> str:
    names = [n for b, n in ((1, "gyro"), (2, "accel"), (32, "GPS")) if bits & b]
    return " and ".join(names) + " sensor failure" if names else ""


def plant_params(airframe: Airframe) -> ParamStore:
    """The firmware's parameter table: PX4 defaults < the airframe file's [params]."""
    return ParamStore(PLANT_PARAMS + Onboard.param_defs(), airframe.params)


def start_state(model: Airframe, pos_ned_m, yaw_rad: float,
                vel_ned_m_s=(0.0, 0.0, 0.0)) -> VehicleState:
    """The state of a trial reset (31010): level at pos_ned_m (NED, m) with heading yaw_rad (rad),
    no rotation; above ground with velocity vel_ned_m_s (NED, m/s) and the rotors of ``model``
    (the physics airframe) at hover speed, on the ground at rest."""
    airborne = pos_ned_m[2] < ON_GROUND_DOWN_M
    rotor = model.hover_rotor_rad_s if airborne else 0.0
    state = VehicleState.at_rest(pos_ned_m, yaw_rad, (rotor,) * 4)
    return state._replace(vel_ned_m_s=tuple(vel_ned_m_s)) if airborne else state


def accelerating(model: Airframe, state: VehicleState, acc_ned_m_s2) -> VehicleState | None:
    """state tilted into the flat-output attitude of acc_ned_m_s2 (NED, m/s^2: thrust axis along
    g - a, state's heading) with the rotors at the thrust m |g - a| (31013); None where that is
    impossible: on the ground, upside down, or beyond the motors' thrust."""
    if state.pos_ned_m[2] >= ON_GROUND_DOWN_M:
        return None
    gx, gy, gz = -acc_ned_m_s2[0], -acc_ned_m_s2[1], GRAVITY_M_S2 - acc_ned_m_s2[2]
    thrust_n = model.mass_kg * math.sqrt(gx * gx + gy * gy + gz * gz)
    if gz <= 0.0 or thrust_n > model.max_total_thrust_n:
        return None
    q = bodyz_to_attitude((gx, gy, gz), yaw_of(state.q_wxyz))
    w = min(model.rotor_max_rad_s, math.sqrt(thrust_n / 4.0 / model.k_thrust_n_s2))
    return state._replace(q_wxyz=q, rotor_rad_s=(w, w, w, w))


class ClosedLoop:
    """Physics + environment + firmware of one vehicle; sim time ``sim_us`` (µs since boot).

    airframe: what the firmware believes (mixer, parameters); the physics flies
    ``scenario.apply_mismatch(airframe)`` (``model``). scenario: a Scenario (or an object with
    its interface: sample, reset, faults, is_empty, apply_mismatch); seed: the seed every
    restart re-seeds it with (None: its own). params: the firmware's table (default
    ``plant_params(airframe)``). state_log: a binary sink that gets one STATE_LOG_RECORD per
    physics step (the plant's --state-log file; the vehicle's state), or None.

    Seed 004's cable-suspended payload: when the scenario has one (its ``payload``, a
    PayloadParams; ``payload_reset_offset_ned_m``), ``payload_params`` is it and ``payload`` its
    true state (PayloadState), both None without one; the physics then integrates vehicle and
    payload together (sitl_plant/physics/payload.py) and the disturbances with target =
    "payload" act on it. At boot it rests on the ground below the attach point, cable slack.
    """

    # The cable-suspended payload (seed 004): its true state and parameters, None without one.
    payload = None
    payload_params = None

    def __init__(self, airframe: Airframe, scenario: Any, *, seed: int | None = None,
                 params: ParamStore | None = None, physics_rate_hz: float = 1000.0,
                 control_rate_hz: float = 250.0, state_log: IO[bytes] | None = None):
        self.airframe = airframe
        self.scenario = scenario
        self.seed = seed
        self.model = scenario.apply_mismatch(airframe)
        self.payload_params: PayloadParams | None = getattr(scenario, "payload", None)
        self.payload_reset_offset_ned_m = tuple(getattr(scenario, "payload_reset_offset_ned_m",
                                                        ZERO3))
        self.physics_dt_us = int(round(1e6 / physics_rate_hz))
        self.control_dt_us = max(self.physics_dt_us, int(round(1e6 / control_rate_hz)))
        self.params = params if params is not None else plant_params(airframe)
        self.commander = Commander(self.params, self.notify)
        self.navigator = Navigator(self.params)
        # the manual modes, orbit and follow-me (docs/flight-modes.md)
        self.manual = ManualFlight(self.params)
        self.orbit = Orbit(self.params)
        self.follow = FollowTarget(self.params)
        self.onboard = Onboard(airframe, self.params)
        self.state_log = state_log
        self._init_vehicle()

    def _init_vehicle(self) -> None:
        self.sim_us = 0
        self.reset_us = 0
        self.next_control_us = 0
        self.state = VehicleState.at_rest()
        self.payload: PayloadState | None = (
            None if self.payload_params is None
            else payload_physics.resting_below(self.state, self.payload_params))
        self.est = self.state
        self.faults = SensorFaults()
        self.faults.schedule(self.scenario.faults, 0.0)
        self.prev_vel = self.state.vel_ned_m_s
        self.specific_force_frd = (0.0, 0.0, -GRAVITY_M_S2)
        self.motor_cmd = (0.0, 0.0, 0.0, 0.0)
        self.battery = BatteryState(4 * 4.2, 0.0, 0.0, 1.0)
        self.offboard_sp: Setpoint | None = None
        self.offboard_us: int | None = None
        self.offboard_stamp_us = -1
        self.last_thrust_norm = 0.0
        self.manual_control_us: int | None = None
        self.manual_input: ManualInput | None = None   # the newest accepted stick input
        self.rc = RcChannels()                         # RC_CHANNELS_OVERRIDE pulses
        self.gcs_heartbeat_us: int | None = None       # the newest HEARTBEAT of a GCS
        self.attitude_target = ((1.0, 0.0, 0.0, 0.0), 0.0)
        self.trajectory_target = TrajectorySetpoint()

    # ---- what the firmware knows ------------------------------------------------------------
    @property
    def landed(self) -> bool:
        """Land detector: on the ground and nearly at rest (PX4 land_detector, simplified)."""
        s = self.state
        v = s.vel_ned_m_s
        return s.pos_ned_m[2] > ON_GROUND_DOWN_M and v[0] * v[0] + v[1] * v[1] + v[2] * v[2] < 0.09

    def view(self) -> VehicleView:
        fresh = (self.offboard_us is not None and
                 self.sim_us - self.offboard_us <= self.params["COM_OF_LOSS_T"] * 1e6)
        values = self.params.values
        manual = (self.manual_control_us is not None and
                  self.sim_us - self.manual_control_us <= values["COM_RC_LOSS_T"] * 1e6)
        gcs_lost = (self.gcs_heartbeat_us is not None and
                    self.sim_us - self.gcs_heartbeat_us > values["COM_DL_LOSS_T"] * 1e6)
        failed = self.faults.health_bits_failed() if self.faults.active else 0
        gps_ok = not self.faults.gps_off if self.faults.active else True
        return VehicleView(
            self.landed, fresh, isinstance(self.offboard_sp, TrajectorySetpoint), manual,
            gps_ok, gps_ok, True, self.battery.remaining > self.params["BAT_LOW_THR"],
            failed == 0, _sensor_reason(failed) if failed else "",
            self.manual_input.throttle if manual and self.manual_input else -1.0, gcs_lost,
            self.battery.remaining)

    def notify(self, severity: int, text: str) -> None:
        """A user-visible event (the plant sends it as STATUSTEXT); here it is only logged."""
        log.info("STATUSTEXT %d %s", severity, text)

    # ---- inputs -----------------------------------------------------------------------------
    def offboard_setpoint(self, sp: Setpoint, stamp_us: int = -1) -> None:
        """The newest offboard setpoint, received now (stamp_us: the sender's time stamp)."""
        self.offboard_sp = sp
        self.offboard_us = self.sim_us
        self.offboard_stamp_us = stamp_us
        if hasattr(sp, "thrust_norm"):
            self.last_thrust_norm = sp.thrust_norm

    def manual_control(self, inp: ManualInput) -> None:
        """Stick input received now (MANUAL_CONTROL or RC_CHANNELS_OVERRIDE, already scaled
        and accepted by COM_RC_IN_MODE: firmware/manual_control.py)."""
        self.manual_input = inp
        self.manual_control_us = self.sim_us

    def enter_mode(self, mode: Mode, takeoff_down_m: float | None = None) -> None:
        """What the new mode needs from the state at entry: the navigator's and the flight
        tasks' (manual modes, orbit, follow-me)."""
        self.navigator.enter(mode, self.est, takeoff_down_m)
        if mode is not Mode.ORBIT:
            self.orbit.stop()
        elif not self.orbit.active:   # entered as a mode, not by DO_ORBIT: PX4's defaults
            self.orbit.command(math.nan, math.nan, math.nan, None, None, self.est)
        if mode.is_manual:
            self.manual.enter(self.est)
        elif mode is Mode.AUTO_FOLLOW_TARGET:
            self.follow.enter(self.est)

    def _task_setpoint(self, mode: Mode, view: VehicleView, dt_s: float):
        """The setpoint of a TASK_MODES mode (docs/flight-modes.md)."""
        inp = self.manual_input if view.manual_fresh and self.manual_input else CENTRED
        if mode is Mode.ORBIT:
            if view.landed:
                return None
            return self.orbit.setpoint(self.est, dt_s, self.navigator._toward,
                                       yaw_rate(inp, self.params))   # RC-controlled yaw
        if mode is Mode.AUTO_FOLLOW_TARGET:
            if view.landed:
                return None
            if self.follow.lost(self.sim_us) and not self.follow.lost_announced:
                self.follow.lost_announced = True
                self.notify(C.SEVERITY_WARNING, "Follow target lost: holding position")
            return self.follow.setpoint(self.est, self.sim_us, dt_s)
        return self.manual.setpoint(mode, inp, self.est, view.landed, dt_s,
                                    self.onboard.cascade.position.hover_thrust)

    def restart(self, state: VehicleState, faults=None) -> None:
        """A trial starts now, in state: injected faults cleared and the scheduled ones (faults,
        default the scenario's) re-armed from now, the scenario clock at 0 with its generators
        re-seeded, the control grid restarted (every trial sees the same phase of control ticks,
        so the same integration chunks, relative to its start) and the cascade reset. Armed
        state and mode are kept.

        With a payload, state's position is the payload's (plus the scenario's
        payload_reset_offset_ned_m, which shifts both): above ground the vehicle goes where the
        payload hangs from it along its thrust axis (hang_payload), on the ground (state
        z >= ON_GROUND_DOWN_M) both rest there, the cable slack."""
        if self.payload_params is not None:
            off = self.payload_reset_offset_ned_m
            p = state.pos_ned_m
            if p[2] < ON_GROUND_DOWN_M:
                state, self.payload = self.hang_payload(
                    state, (p[0] + off[0], p[1] + off[1], p[2] + off[2]))
            else:
                state = state._replace(pos_ned_m=(p[0] + off[0], p[1] + off[1], p[2]))
                self.payload = payload_physics.resting_below(state, self.payload_params)
        self.state = state
        self.est = state
        self.faults.channels.clear()
        self.faults.schedule(self.scenario.faults if faults is None else faults,
                             self.sim_us * 1e-6)
        self.prev_vel = state.vel_ned_m_s
        self.reset_us = self.sim_us
        self.next_control_us = self.sim_us
        self.scenario.reset(self.seed)
        self.onboard.reset()

    def hang_payload(self, state: VehicleState,
                     payload_ned_m) -> tuple[VehicleState, PayloadState]:
        """(vehicle, payload) in equilibrium for state's thrust: state's attitude, velocity and
        rotors as built for the vehicle alone (start_state, accelerating: thrust m |g - a| along
        the body z axis), the rotors sped up to carry the payload too ((m + m_l) |g - a|, at
        most rotor_max_rad_s), the payload at payload_ned_m (NED, m) moving with the vehicle,
        and the vehicle where the cable hangs along its thrust axis (the body z axis, the
        payload's equilibrium direction under that acceleration), stretched by the static
        m_l |g - a| / k."""
        p, m = self.payload_params, self.model
        kt = m.k_thrust_n_s2
        g_minus_a = sum(kt * w * w for w in state.rotor_rad_s) / m.mass_kg
        scale = math.sqrt((m.mass_kg + p.mass_kg) / m.mass_kg)
        rotors = tuple(min(m.rotor_max_rad_s, w * scale) for w in state.rotor_rad_s)
        r = Q.dcm_z(state.q_wxyz)
        a = Q.rotate_frd_to_ned(state.q_wxyz, p.attach_frd_m)
        length = p.cable_length_m + p.mass_kg * g_minus_a / p.cable_stiffness_n_m
        pos = tuple(payload_ned_m[i] - length * r[i] - a[i] for i in range(3))
        return (state._replace(pos_ned_m=pos, rotor_rad_s=rotors),
                PayloadState(tuple(payload_ned_m), tuple(state.vel_ned_m_s)))

    def fly_offboard(self, sp: Setpoint) -> None:
        """Arm (forced: a trial may start in the air) and switch to OFFBOARD with sp as the first
        setpoint, as a ground station and the offboard node do before a trial."""
        self.offboard_setpoint(sp)
        if self.commander.arm_disarm(True, True, self.sim_us, self.view()) != \
                mavlink.MAV_RESULT_ACCEPTED:
            raise RuntimeError("the commander refused to arm")
        if self.commander.request_mode(Mode.OFFBOARD, self.view()) != mavlink.MAV_RESULT_ACCEPTED:
            raise RuntimeError("the commander refused OFFBOARD")

    def fly_period(self, sp: Setpoint, until_us: int, first: bool) -> None:
        """One offboard period flown in-process, as the offboard node flies it over the link:
        sp is the newest setpoint (the first one arms into OFFBOARD, fly_offboard), then the
        loop steps to until_us (sim time, µs)."""
        if first:
            self.fly_offboard(sp)
        else:
            self.offboard_setpoint(sp)
        self.advance_to(until_us)

    # ---- the simulation step ----------------------------------------------------------------
    def _control(self, dt_s: float) -> None:
        view = self.view()
        cmdr = self.commander
        cmdr.update(self.sim_us, view)
        if cmdr.mode_changed:
            cmdr.mode_changed = False
            self.enter_mode(cmdr.mode)
        if not cmdr.armed or cmdr.terminated:
            self.motor_cmd = (0.0, 0.0, 0.0, 0.0)
            self.onboard.reset()
            return
        if cmdr.mode is Mode.OFFBOARD:
            sp = self.offboard_sp
        elif cmdr.mode in TASK_MODES:
            sp = self._task_setpoint(cmdr.mode, view, dt_s)
        else:
            sp = self.navigator.setpoint(cmdr.mode, self.est, view.landed, dt_s)
            if cmdr.mode is Mode.AUTO_TAKEOFF and self.navigator.takeoff_done:
                target = self.navigator._carrot
                cmdr.request_mode(Mode.AUTO_LOITER, view)
                cmdr.mode_changed = False
                self.navigator.hold_at(target, self.navigator.hold_yaw_rad)
        if isinstance(sp, TrajectorySetpoint):
            self.trajectory_target = sp
        self.motor_cmd = self.onboard.update(sp, self.est, dt_s, view.landed)
        if isinstance(sp, AttitudeSetpoint):
            self.attitude_target = (sp.q_wxyz, sp.thrust_norm)
        else:
            self.attitude_target = self.onboard.attitude_target

    def advance_to(self, target_us: int) -> None:
        """Step physics (and the controller when due) until sim time reaches target_us."""
        if self.payload_params is not None:
            self._advance_with_payload(target_us)
            return
        step_us = self.physics_dt_us
        dt = step_us * 1e-6
        scenario, faults, values = self.scenario, self.faults, self.params.values
        while self.sim_us < target_us:
            if self.sim_us >= self.next_control_us:
                self._control(self.control_dt_us * 1e-6)
                self.next_control_us += self.control_dt_us
            end = min(self.next_control_us, target_us)
            n = max(1, (end - self.sim_us) // step_us)
            # The environment is sampled once per chunk (at most one control period) and held
            # over it: chunk boundaries fall at fixed sim times, so runs stay deterministic.
            ext = NO_EXTERNAL if scenario.is_empty else scenario.sample(
                (self.sim_us - self.reset_us) * 1e-6, n * dt, self.state)
            if self.state_log is None:   # one accelerated call integrates the whole chunk
                self.state = step_n(self.state, self._actuated(), dt, n, self.model, ext)
                self.sim_us += n * step_us
            else:
                self._steps(n, dt, ext)
            self.battery = battery_step(self.battery, sum(self.motor_cmd) * 0.25, n * dt,
                                        int(values["BAT1_N_CELLS"]), values["BAT1_CAPACITY"],
                                        faults.battery_empty)
            self._update_imu(n * dt)
            self._update_estimate()

    def _advance_with_payload(self, target_us: int) -> None:
        """advance_to with the payload: the same chunks, control ticks, battery, IMU and
        estimate, the joint vehicle + payload step (C accelerator) and the payload's force."""
        step_us = self.physics_dt_us
        dt = step_us * 1e-6
        scenario, faults, values = self.scenario, self.faults, self.params.values
        params, pstep = self.payload_params, payload_physics.step_n
        while self.sim_us < target_us:
            if self.sim_us >= self.next_control_us:
                self._control(self.control_dt_us * 1e-6)
                self.next_control_us += self.control_dt_us
            end = min(self.next_control_us, target_us)
            n = max(1, (end - self.sim_us) // step_us)
            ext, force = (NO_EXTERNAL, ZERO3) if scenario.is_empty else \
                scenario.sample_with_payload((self.sim_us - self.reset_us) * 1e-6, n * dt,
                                             self.state)
            if self.state_log is None:
                self.state, self.payload = pstep(self.state, self.payload, self._actuated(), dt,
                                                 n, self.model, params, ext, force)
                self.sim_us += n * step_us
            else:
                self._steps(n, dt, ext, force)
            self.battery = battery_step(self.battery, sum(self.motor_cmd) * 0.25, n * dt,
                                        int(values["BAT1_N_CELLS"]), values["BAT1_CAPACITY"],
                                        faults.battery_empty)
            self._update_imu(n * dt)
            self._update_estimate()

    def _steps(self, n: int, dt: float, ext, payload_force=None) -> None:
        """n single physics steps with one state-log record each; the same floats as one
        n-step call (the accelerator loops the same RK4 step)."""
        log_file, cmd = self.state_log, self._actuated()
        for _ in range(n):
            if payload_force is None:
                self.state = s = step_n(self.state, cmd, dt, 1, self.model, ext)
            else:
                self.state, self.payload = payload_physics.step_n(
                    self.state, self.payload, cmd, dt, 1, self.model, self.payload_params, ext,
                    payload_force)
                s = self.state
            self.sim_us += self.physics_dt_us
            log_file.write(STATE_LOG_RECORD.pack(
                self.sim_us, *s.pos_ned_m, *s.vel_ned_m_s, *s.q_wxyz, *s.omega_frd_rad_s,
                *s.rotor_rad_s))

    def _actuated(self):
        """Motor commands as the motors execute them (injected motor faults applied)."""
        if not self.faults.active:
            return self.motor_cmd
        return self.faults.motors(self.motor_cmd, self.sim_us * 1e-6)

    def _update_estimate(self) -> None:
        """The firmware's estimate: truth, or truth with the active sensor faults."""
        f = self.faults
        if not (f.scheduled or f.active):   # the common case, three times a period
            self.est = self.state
            return
        if f.scheduled and f.scheduled[0][0] <= self.sim_us * 1e-6:
            for text in f.update(self.sim_us * 1e-6, self.state):
                self.notify(C.SEVERITY_WARNING, f"Scenario fault: {text}")
        self.est = f.measure(self.state, self.sim_us * 1e-6) if f.active else self.state

    def _update_imu(self, dt_s: float) -> None:
        v, pv = self.state.vel_ned_m_s, self.prev_vel
        a = ((v[0] - pv[0]) / dt_s, (v[1] - pv[1]) / dt_s, (v[2] - pv[2]) / dt_s - GRAVITY_M_S2)
        self.specific_force_frd = self.faults.accel(Q.rotate_ned_to_frd(self.state.q_wxyz, a),
                                                    self.sim_us * 1e-6)
        self.prev_vel = v
