"""The plant process: the closed loop (physics + environment + PX4-like firmware) behind two
MAVLink links.

``sitl_plant.closed_loop.ClosedLoop`` steps the vehicle without I/O; the Plant is that loop with
its links, message handlers, telemetry streams and lockstep around it. Simulated time advances in
physics steps (1 kHz default) with the onboard controller at its own rate (250 Hz default),
either paced by the wall clock (times a speed factor, as PX4_SIM_SPEED_FACTOR) or in lockstep
with an offboard peer, itself paced by that factor unless it is 0 (docs/architecture.md "Time",
docs/closed-loop.md).
"""
from __future__ import annotations

import logging
import math
import select
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from mavcore.fastcodec import decode_set_attitude_target
from mavcore.geo import DEFAULT_HOME, Geo
from mavcore.link import Endpoint, Link, Router
from mavcore.model import rotation as Q
from mavcore.model.airframe import load_airframe
from mavcore.model.rotation import q_to_euler, yaw_of
from mavcore.params.protocol import ParamProtocol
from mavcore import statustext
from sitl_plant.closed_loop import ClosedLoop, plant_params
from sitl_plant.environment import load_scenario
from sitl_plant.firmware import commander as C
from sitl_plant.firmware.mavlink_receiver import MavlinkReceiver
from sitl_plant.firmware.lockstep import RESYNC_S, Lockstep
from sitl_plant.firmware.payload_component import PayloadComponent
from sitl_plant.firmware.sign_control import SIGN_NON_USB, SignControl
from sitl_plant.firmware.telemetry import BUILDERS, StreamSet

ODOMETRY_ID = mavlink.MAVLINK_MSG_ID_ODOMETRY
from sitl_plant.firmware.ulog import default_root
from sitl_plant.firmware.vehicle_files import VehicleFiles
from sitl_plant.vehicle_actions import VehicleActions
from sitl_plant.flight_mode_actions import FlightModeActions
from sitl_plant.mission_system import MissionSystem
from mavcore.wire import PAYLOAD_COMPID, PLANT_COMPID

log = logging.getLogger("sitl_plant")

# Faster than real time, stream messages on the GCS link are sent in batches at least this
# often (wall s): a ground station sees telemetry at 50 Hz wall, at a fraction of the wake-ups
# (links.Link.defer). The API link keeps one message per datagram (lockstep peers, MAVSDK).
TELEMETRY_FLUSH_S = 0.02


@dataclass(frozen=True)
class PlantConfig:
    instance: int = 0
    airframe: str = "x500"
    scenario: str = "calm"
    seed: int | None = None
    speed_factor: float = 1.0      # SIM_SPEED_FAC at boot; 0: lockstep unpaced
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
    root: str | None = None        # the vehicle's root directory (logs, FTP); None: default_root
    dataman: str | None = None     # keep missions, fences and rally points in this file
    signing_key: str | None = None  # MAVLink 2 signing key file (firmware/sign_control.py)
    param_pck: bool = False        # serve @PARAM/param.pck over FTP, as PX4 main (docs/logs.md)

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


class Plant(VehicleActions, FlightModeActions, ClosedLoop):
    """The closed loop with its I/O: links and routing, receiver, telemetry, lockstep, PARAM_*."""

    def __init__(self, cfg: PlantConfig):
        self.cfg = cfg
        self.sysid = cfg.instance + 1
        airframe = load_airframe(cfg.airframe)              # what the firmware believes
        scenario = load_scenario(cfg.scenario, cfg.seed)
        params = plant_params(airframe)
        params.set("MAV_SYS_ID", self.sysid)
        params.set("SIM_SPEED_FAC", cfg.speed_factor)
        if cfg.signing_key:   # signing required on every link (the plant has no USB link)
            params.set("MAV_SIGN_CFG", SIGN_NON_USB)
        ClosedLoop.__init__(self, airframe, scenario, seed=cfg.seed, params=params,
                            physics_rate_hz=cfg.physics_rate_hz,
                            control_rate_hz=cfg.control_rate_hz)
        self.geo = Geo(*cfg.home)
        # flight logs, log download, MAVLink FTP (docs/logs.md)
        self.files = VehicleFiles(self, cfg.root or default_root(cfg.instance),
                                  param_pck=cfg.param_pck)
        self.links: list[Link] = []
        self.streams: dict[str, StreamSet] = {}
        for name, (bind, remote) in cfg.endpoints().items():
            # the GCS link batches its streams faster than real time; the API link never does
            # (lockstep peers read one frame per datagram)
            self.links.append(Link(name, bind, remote, self.sysid, PLANT_COMPID,
                                   batch_streams=name == "gcs"))
            self.streams[name] = StreamSet(api_link=name == "api")
        self.router = Router(self.links, self.sysid)
        self.rx_rejected = 0
        self.signing = SignControl(self, cfg.signing_key)   # MAVLink 2 signing, as PX4
        self.payload_component = PayloadComponent(self)
        if self.payload is not None:   # component 169 exists only with a payload
            self.router.also_own.add(PAYLOAD_COMPID)
        self.missions = MissionSystem(self, cfg.dataman)   # before the receiver: its handlers
        self.receiver = MavlinkReceiver(self)
        self.lockstep = Lockstep(self, cfg.lockstep_timeout_s)
        self.param_protocol = ParamProtocol(self.params, lambda: self.links)
        self.state_log = open(cfg.state_log, "wb") if cfg.state_log else None   # the loop's sink
        self.running = True
        self._hb_state = None
        self._next_flush_s = 0.0
        self.load_permille = 0.0
        self._euler_at = -1
        self._euler = (0.0, 0.0, 0.0)
        self._text_id = 0

    # ---- derived views ----------------------------------------------------------------------
    @property
    def speed_factor(self) -> float:
        """SIM_SPEED_FAC: sim seconds per wall second asked for (0: lockstep unpaced)."""
        return self.params.values["SIM_SPEED_FAC"]

    @property
    def realtime_factor(self) -> float:
        """The speed of the real-time loop (no lockstep): SIM_SPEED_FAC, or 1 where it is 0."""
        return self.params.values["SIM_SPEED_FAC"] or 1.0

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
        """STATUSTEXT on every link; a text longer than 50 characters goes in MAVLink 2 chunks
        (one id, chunk_seq 0, 1, ...) that ground stations join, as PX4 sends it
        (mavcore/statustext.py)."""
        log.info("STATUSTEXT %d %s", severity, text)
        self.files.text(severity, text)
        self._send_text(self.links, severity, text)

    def say(self, link: Link, severity: int, text: str) -> None:
        """notify on one link only (an answer to who asked)."""
        log.info("STATUSTEXT %d %s (to the %s link)", severity, text, link.name)
        self._send_text((link,), severity, text)

    def _send_text(self, links, severity: int, text: str) -> None:
        self._text_id = self._text_id % 0xFFFF + 1    # 1..65535: id 0 means "not chunked"
        chunks = statustext.split(text, self._text_id)
        for link in links:
            for data, text_id, seq in chunks:
                link.send(link.mav.statustext_encode(severity, data, text_id, seq))

    def reject(self, reason: str) -> None:
        self.rx_rejected += 1
        log.warning("rejected input #%d: %s", self.rx_rejected, reason)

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
                # the per-period setpoint: fast path (signed with the link's key when it signs)
                sat = decode_set_attitude_target(data, link.signing)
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
        factor = self.speed_factor
        cap = factor > 1.05 or (factor == 0.0 and self.lockstep.active)   # faster than real time
        self.missions.tick()    # mission events, geofence, transfer retries (mission_system)
        c = self.commander
        hb_state = (c.mode, c.armed, c.failsafe, c.terminated)
        if hb_state != self._hb_state:  # a change is announced at once, at its sim time
            self._hb_state = hb_state
            for link in self.links:
                link.send(BUILDERS[mavlink.MAVLINK_MSG_ID_HEARTBEAT](self, link.mav))
        if self.payload_component.interval_us:
            self.payload_component.send_due(self.sim_us)
        self.send_flight_mode_telemetry()   # ORBIT_EXECUTION_STATUS (flight_mode_actions.py)
        exchange = self.lockstep.link if self.lockstep.active else None
        for link in self.links:
            for mid in self.streams[link.name].due(self.sim_us, wall, cap):
                if link is exchange and mid == ODOMETRY_ID:
                    # the lockstep exchange carries every period's state (with the payload's
                    # first); a stream copy sent after the advance would reach the peer before
                    # that period's payload sample
                    continue
                if cap and link.batch_streams:   # batched, flushed every TELEMETRY_FLUSH_S
                    link.defer(BUILDERS[mid](self, link.mav))
                else:
                    link.send(BUILDERS[mid](self, link.mav))
            if not cap or wall >= self._next_flush_s:
                link.flush()
        if cap and wall >= self._next_flush_s:
            self._next_flush_s = wall + TELEMETRY_FLUSH_S
        self.param_protocol.pump()
        self.files.update()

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
            self.missions.protocol.pump()
            self.poll(min(0.1, next_hb - now))
        if self.running and not self.lockstep.active:
            self.notify(C.SEVERITY_WARNING, "No lockstep peer: running in real time")

    def run(self) -> None:
        """The main loop; returns when stopped or after cfg.duration_s of wall time."""
        end_wall = time.monotonic() + self.cfg.duration_s if self.cfg.duration_s else math.inf
        if self.cfg.lockstep_wait_s > 0:
            self.wait_for_lockstep_peer()
        wall0, sim0 = time.monotonic(), self.sim_us
        speed = self.realtime_factor
        while self.running and time.monotonic() < end_wall:
            if self.lockstep.active:
                self.lockstep.cycle()   # paced by SIM_SPEED_FAC there (firmware/lockstep.py)
                wall0, sim0 = time.monotonic(), self.sim_us
                continue
            if self.realtime_factor != speed:   # SIM_SPEED_FAC changed: a new schedule from now
                speed, wall0, sim0 = self.realtime_factor, time.monotonic(), self.sim_us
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
            if now - wall_target > RESYNC_S:  # fell behind: do not try to catch up in a burst
                wall0, sim0 = now, self.sim_us

    def close(self) -> None:
        self.files.close()
        for link in self.links:
            link.close()
        if self.state_log is not None:
            self.state_log.close()
