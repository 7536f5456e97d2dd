"""The plant process: physics + environment + PX4-like firmware behind two MAVLink links.

The loop advances simulated time in physics steps (1 kHz default) with the onboard controller
running at its own rate (250 Hz default), either paced by the wall clock (times a speed factor,
as PX4_SIM_SPEED_FACTOR) or in lockstep with an offboard peer (docs/architecture.md).
"""
from __future__ import annotations

import logging
import math
import select
import struct
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from sitl_plant.environment import load_scenario
from sitl_plant.firmware import commander as C
from sitl_plant.firmware.commander import Commander, VehicleView
from mavcore.geo import DEFAULT_HOME, BatteryState, Geo, battery_step
from sitl_plant.firmware.mavlink_receiver import MavlinkReceiver
from mavcore.link import Endpoint, Link, Router
from sitl_plant.firmware.lockstep import Lockstep
from mavcore.px4_mode import Mode
from mavcore.model.rotation import q_to_euler, yaw_of
from sitl_plant.firmware.navigator import Navigator
from sitl_plant.firmware.onboard import Onboard
from mavcore.params.protocol import ParamProtocol
from mavcore.params.store import ParamStore
from sitl_plant.firmware.paramdefs import PLANT_PARAMS
from sitl_plant.firmware.sensors import SensorFaults
from sitl_plant.firmware.setpoints import AttitudeSetpoint, TrajectorySetpoint
from sitl_plant.firmware.telemetry import BUILDERS, StreamSet
from sitl_plant.vehicle_actions import VehicleActions
from mavcore.fastcodec import decode_set_attitude_target
from mavcore.wire import PLANT_COMPID
from mavcore.model import rotation as Q
from mavcore.model.airframe import GRAVITY_M_S2 as GRAVITY, load_airframe
from sitl_plant.physics.dynamics import step_n
from mavcore.model.state import NO_EXTERNAL, VehicleState

log = logging.getLogger("sitl_plant")

STATE_LOG_RECORD = struct.Struct("<q17d")
# Faster than real time, stream messages on the GCS link are sent in batches at least this
# often (wall s): a ground station sees telemetry at 50 Hz wall, at a fraction of the wake-ups
# (links.Link.defer). The API link keeps one message per datagram (lockstep peers, MAVSDK).
TELEMETRY_FLUSH_S = 0.02


def _sensor_reason(bits: int) -> str:
    names = [n for b, n in ((1, "gyro"), (2, "accel"), (32, "GPS")) if bits & b]
    return " and ".join(names) + " sensor failure" if names else ""


@dataclass(frozen=True)
class PlantConfig:
    instance: int = 0
    airframe: str = "x500"
    scenario: str = "calm"
    seed: int | None = None
    speed_factor: float = 1.0
    physics_rate_hz: float = 1000.0
    control_rate_hz: float = 250.0
    lockstep_timeout_s: float = 1.0
    gcs_bind: Endpoint | None = None
    gcs_remote: Endpoint | None = None
    api_bind: Endpoint | None = None
    api_remote: Endpoint | None = None
    home: tuple[float, float, float] = DEFAULT_HOME
    state_log: str | None = None
    duration_s: float | None = None
    lockstep_wait_s: float = 0.0   # > 0: start paused at t = 0, waiting for a lockstep peer

    def endpoints(self) -> dict[str, tuple[Endpoint, Endpoint]]:
        """PX4 SITL's ports (px4-rc.mavlink) unless overridden."""
        n = self.instance
        api_remote_port = 14540 + n if n <= 9 else 14549
        return {
            "gcs": (self.gcs_bind or Endpoint("0.0.0.0", 18570 + n),
                    self.gcs_remote or Endpoint("127.0.0.1", 14550)),
            "api": (self.api_bind or Endpoint("0.0.0.0", 14580 + n),
                    self.api_remote or Endpoint("127.0.0.1", api_remote_port)),
        }


class Plant(VehicleActions):
    def __init__(self, cfg: PlantConfig):
        self.cfg = cfg
        self.sysid = cfg.instance + 1
        self.airframe = load_airframe(cfg.airframe)       # what the firmware believes
        self.scenario = load_scenario(cfg.scenario, cfg.seed)
        self.model = self.scenario.apply_mismatch(self.airframe)  # what the physics flies
        self.physics_dt_us = int(round(1e6 / cfg.physics_rate_hz))
        self.control_dt_us = max(self.physics_dt_us, int(round(1e6 / cfg.control_rate_hz)))
        self.params = ParamStore(PLANT_PARAMS + Onboard.param_defs(), self.airframe.params)
        self.params.set("MAV_SYS_ID", self.sysid)
        self.geo = Geo(*cfg.home)
        self.commander = Commander(self.params, self.notify)
        self.navigator = Navigator(self.params)
        self.onboard = Onboard(self.airframe, self.params)
        self.links: list[Link] = []
        self.streams: dict[str, StreamSet] = {}
        for name, (bind, remote) in cfg.endpoints().items():
            # the GCS link batches its streams faster than real time; the API link never does
            # (lockstep peers read one frame per datagram)
            self.links.append(Link(name, bind, remote, self.sysid, PLANT_COMPID,
                                   batch_streams=name == "gcs"))
            self.streams[name] = StreamSet(api_link=name == "api")
        self.router = Router(self.links, self.sysid)
        self.receiver = MavlinkReceiver(self)
        self.lockstep = Lockstep(self, cfg.lockstep_timeout_s)
        self.param_protocol = ParamProtocol(self.params, lambda: self.links)
        self.state_log = open(cfg.state_log, "wb") if cfg.state_log else None
        self.running = True
        self._hb_state = None
        self._next_flush_s = 0.0
        self.rx_rejected = 0
        self.load_permille = 0.0
        self._init_vehicle()

    def _init_vehicle(self) -> None:
        self.sim_us = 0
        self.reset_us = 0
        self.next_control_us = 0
        self.state = VehicleState.at_rest()
        self.est = self.state
        self.faults = SensorFaults()
        self.faults.schedule(self.scenario.faults, 0.0)
        self.prev_vel = self.state.vel_ned_m_s
        self.specific_force_frd = (0.0, 0.0, -GRAVITY)
        self.motor_cmd = (0.0, 0.0, 0.0, 0.0)
        self.battery = BatteryState(4 * 4.2, 0.0, 0.0, 1.0)
        self.offboard_sp = None
        self.offboard_us: int | None = None
        self.offboard_stamp_us = -1
        self.last_thrust_norm = 0.0
        self.manual_control_us: int | None = None
        self.attitude_target = ((1.0, 0.0, 0.0, 0.0), 0.0)
        self.trajectory_target = TrajectorySetpoint()
        self._euler_at = -1
        self._euler = (0.0, 0.0, 0.0)

    # ---- derived views ----------------------------------------------------------------------
    @property
    def time_usec(self) -> int:
        return self.sim_us

    @property
    def time_boot_ms(self) -> int:
        return (self.sim_us // 1000) & 0xFFFFFFFF

    @property
    def euler_rad(self) -> tuple[float, float, float]:
        if self._euler_at != self.sim_us:
            self._euler, self._euler_at = q_to_euler(self.est.q_wxyz), self.sim_us
        return self._euler

    @property
    def landed(self) -> bool:
        """Land detector: on the ground and nearly at rest (PX4 land_detector, simplified)."""
        s = self.state
        v = s.vel_ned_m_s
        return s.pos_ned_m[2] > -0.05 and v[0] * v[0] + v[1] * v[1] + v[2] * v[2] < 0.09

    def view(self) -> VehicleView:
        fresh = (self.offboard_us is not None and
                 self.sim_us - self.offboard_us <= self.params["COM_OF_LOSS_T"] * 1e6)
        manual = (self.manual_control_us is not None and
                  self.sim_us - self.manual_control_us < 1_000_000)
        failed = self.faults.health_bits_failed() if self.faults.active else 0
        gps_ok = not self.faults.gps_off if self.faults.active else True
        return VehicleView(
            self.landed, fresh, isinstance(self.offboard_sp, TrajectorySetpoint), manual,
            gps_ok, gps_ok, True, self.battery.remaining > self.params["BAT_LOW_THR"],
            failed == 0, _sensor_reason(failed) if failed else "")

    def body_yaw_to_ned(self, v):
        yaw = yaw_of(self.est.q_wxyz)
        c, s = math.cos(yaw), math.sin(yaw)
        return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])

    def body_to_ned(self, v):
        if any(math.isnan(x) for x in v):
            return v
        return Q.rotate_frd_to_ned(self.est.q_wxyz, v)

    # ---- events -----------------------------------------------------------------------------
    def notify(self, severity: int, text: str) -> None:
        log.info("STATUSTEXT %d %s", severity, text)
        for link in self.links:
            link.send(link.mav.statustext_encode(severity, text.encode()[:50]))

    def reject(self, reason: str) -> None:
        self.rx_rejected += 1
        log.warning("rejected input #%d: %s", self.rx_rejected, reason)

    # ---- the simulation step ----------------------------------------------------------------
    def _control(self, dt_s: float) -> None:
        view = self.view()
        cmdr = self.commander
        cmdr.update(self.sim_us, view)
        if cmdr.mode_changed:
            cmdr.mode_changed = False
            self.navigator.enter(cmdr.mode, self.est)
        if not cmdr.armed or cmdr.terminated:
            self.motor_cmd = (0.0, 0.0, 0.0, 0.0)
            self.onboard.reset()
            return
        if cmdr.mode is Mode.OFFBOARD:
            sp = self.offboard_sp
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

    def _steps(self, n: int, dt: float, ext) -> None:
        """n single physics steps with one state-log record each; the same floats as one
        n-step call (the accelerator loops the same RK4 step)."""
        log_file, cmd = self.state_log, self._actuated()
        for _ in range(n):
            self.state = s = step_n(self.state, cmd, dt, 1, self.model, ext)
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
        a = ((v[0] - pv[0]) / dt_s, (v[1] - pv[1]) / dt_s, (v[2] - pv[2]) / dt_s - GRAVITY)
        self.specific_force_frd = self.faults.accel(Q.rotate_ned_to_frd(self.state.q_wxyz, a),
                                                    self.sim_us * 1e-6)
        self.prev_vel = v

    # ---- I/O --------------------------------------------------------------------------------
    def poll(self, timeout_s: float) -> None:
        """Wait up to timeout_s for input and handle everything that arrived."""
        try:
            ready, _, _ = select.select(self.links, [], [], max(0.0, timeout_s))
        except InterruptedError:
            return
        if not ready and timeout_s > 0:   # idle (e.g. a stalled peer): nothing stays queued
            for link in self.links:
                link.flush()
        for link in ready:
            for data, _addr in link.receive():
                sat = decode_set_attitude_target(data)   # the per-period setpoint: fast path
                if sat is not None and sat.target_system == self.sysid and \
                        sat.target_component == PLANT_COMPID:   # for us: nothing to forward
                    self.router.learn(sat, link)
                    self.receiver.handle(sat, link)
                    continue
                for msg in link.parse(data):
                    if msg is None or msg.get_type() == "BAD_DATA":
                        self.reject(f"{link.name}: malformed frame ({len(data)} bytes)")
                        continue
                    self.router.learn(msg, link)
                    if self.router.route(msg, link):
                        self.receiver.handle(msg, link)

    def send_telemetry(self) -> None:
        wall = time.monotonic()
        cap = self.lockstep.active or self.cfg.speed_factor > 1.05
        c = self.commander
        hb_state = (c.mode, c.armed, c.failsafe, c.terminated)
        if hb_state != self._hb_state:  # a change is announced at once, at its sim time
            self._hb_state = hb_state
            for link in self.links:
                link.send(BUILDERS[mavlink.MAVLINK_MSG_ID_HEARTBEAT](self, link.mav))
        for link in self.links:
            for mid in self.streams[link.name].due(self.sim_us, wall, cap):
                if cap and link.batch_streams:   # batched, flushed every TELEMETRY_FLUSH_S
                    link.defer(BUILDERS[mid](self, link.mav))
                else:
                    link.send(BUILDERS[mid](self, link.mav))
            if not cap or wall >= self._next_flush_s:
                link.flush()
        if cap and wall >= self._next_flush_s:
            self._next_flush_s = wall + TELEMETRY_FLUSH_S
        self.param_protocol.pump()

    def wait_for_lockstep_peer(self) -> None:
        """Hold sim time at 0 until a peer enables lockstep (so a lockstep run is deterministic
        from boot), for at most cfg.lockstep_wait_s; then run in real time and say so."""
        end = time.monotonic() + self.cfg.lockstep_wait_s
        next_hb = 0.0
        while self.running and not self.lockstep.active and time.monotonic() < end:
            now = time.monotonic()
            if now >= next_hb:  # heartbeats let peers find us; no sim time passes
                for link in self.links:
                    link.send(BUILDERS[mavlink.MAVLINK_MSG_ID_HEARTBEAT](self, link.mav))
                next_hb = now + 1.0
            self.param_protocol.pump()
            self.poll(min(0.1, next_hb - now))
        if self.running and not self.lockstep.active:
            self.notify(C.SEVERITY_WARNING, "No lockstep peer: running in real time")

    def run(self) -> None:
        """The main loop; returns when stopped or after cfg.duration_s of wall time."""
        end_wall = time.monotonic() + self.cfg.duration_s if self.cfg.duration_s else math.inf
        if self.cfg.lockstep_wait_s > 0:
            self.wait_for_lockstep_peer()
        wall0, sim0 = time.monotonic(), self.sim_us
        speed = self.cfg.speed_factor
        while self.running and time.monotonic() < end_wall:
            if self.lockstep.active:
                self.lockstep.cycle()
                wall0, sim0 = time.monotonic(), self.sim_us
                continue
            target = self.sim_us + self.control_dt_us - (self.sim_us % self.control_dt_us)
            wall_target = wall0 + (target - sim0) * 1e-6 / speed
            while True:
                remaining = wall_target - time.monotonic()
                self.poll(remaining)
                if remaining <= 0 or self.lockstep.active or not self.running:
                    break
            if self.lockstep.active or not self.running:
                continue
            busy0 = time.monotonic()
            self.advance_to(target)
            self.send_telemetry()
            now = time.monotonic()
            self.load_permille = 0.99 * self.load_permille + 0.01 * 1000 * min(
                1.0, (now - busy0) * 1e6 * speed / self.control_dt_us)
            if now - wall_target > 0.25:  # fell behind: do not try to catch up in a burst
                wall0, sim0 = now, self.sim_us

    def close(self) -> None:
        for link in self.links:
            link.close()
        if self.state_log is not None:
            self.state_log.close()
