"""What the vehicle does when asked over MAVLink (by sitl_plant/firmware/mavlink_receiver.py):
mode requests, offboard setpoints, reposition, failure injection and the trial resets
(wire.CMD_RESET, wire.CMD_RESET_ACC).

A mixin of sitl_plant.simulator.Plant over its sitl_plant.closed_loop.ClosedLoop (it uses the
loop's state, commander, navigator, onboard cascade, faults and scenario, and the Plant's
lockstep and STATUSTEXT); kept apart so that simulator.py is the loop's I/O. Semantics:
docs/architecture.md ("The wire contract", "Reset").
"""
from __future__ import annotations

import logging
import math

from pymavlink.dialects.v20 import common as mavlink

from mavcore.model.rotation import yaw_of
from mavcore.px4_mode import Mode
from sitl_plant.closed_loop import ClosedLoop, accelerating, start_state
from sitl_plant.firmware import commander as C

log = logging.getLogger("sitl_plant")


class VehicleActions:
    _last_reset = None   # (position, yaw, velocity) of the newest trial reset (31010)
    _last_reset_acc = None   # the acceleration (31013) done after it, in its period

    def request_mode(self, mode: Mode | None, takeoff_down_m: float | None = None) -> int:
        before = self.commander.mode
        result = self.commander.request_mode(mode, self.view())
        if result == mavlink.MAV_RESULT_ACCEPTED and (self.commander.mode is not before or
                                                mode is Mode.AUTO_TAKEOFF):
            self.enter_mode(self.commander.mode, takeoff_down_m)
            self.commander.mode_changed = False
        return result

    def offboard_setpoint(self, sp, stamp_us: int) -> None:
        if self.lockstep.stale(stamp_us):   # a period already flown: late or repeated
            return
        ClosedLoop.offboard_setpoint(self, sp, stamp_us)
        self.lockstep.setpoint_arrived(stamp_us)

    def reposition(self, lat: float, lon: float, alt: float, yaw_rad: float,
                   speed_m_s: float = -1.0) -> int:
        """MAV_CMD_DO_REPOSITION as PX4's navigator: NaN keeps a coordinate, yaw in rad (NaN
        keeps the heading), ground speed param1 (-1 or NaN: MPC_XY_CRUISE); then Hold there."""
        if not self.commander.armed or self.landed:
            return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        here = self.est.pos_ned_m
        target = self.geo.to_local(lat if math.isfinite(lat) else 0.0,
                                   lon if math.isfinite(lon) else 0.0,
                                   alt if math.isfinite(alt) else 0.0)
        target = (target[0] if math.isfinite(lat) else here[0],
                  target[1] if math.isfinite(lon) else here[1],
                  target[2] if math.isfinite(alt) else here[2])
        result = self.request_mode(Mode.AUTO_LOITER)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            yaw = yaw_rad if math.isfinite(yaw_rad) else yaw_of(self.est.q_wxyz)
            speed = speed_m_s if math.isfinite(speed_m_s) and speed_m_s > 0 else \
                self.params["MPC_XY_CRUISE"]
            self.navigator.reposition(here, target, yaw, speed)
        return result

    @property
    def failed_sensor_bits(self) -> int:
        return self.faults.health_bits_failed()

    @property
    def gps_failed(self) -> bool:
        return self.faults.gps_off

    def inject_failure(self, unit: float, kind: float, instance: float) -> int:
        """MAV_CMD_INJECT_FAILURE (PX4 semantics, firmware/sensors.py)."""
        ok, text = self.faults.inject(int(unit), int(kind), int(instance), self.sim_us * 1e-6,
                                      self.state, self.motor_cmd)
        if not ok:
            log.info("failure injection not supported: %s", text)
            return mavlink.MAV_RESULT_UNSUPPORTED
        self.notify(C.SEVERITY_WARNING, f"Failure injected: {text}")
        self._update_estimate()
        return mavlink.MAV_RESULT_ACCEPTED

    def reset(self, pos_ned_m, yaw_rad: float, vel_ned_m_s=(0.0, 0.0, 0.0)) -> int:
        """Place the vehicle level at pos_ned_m with heading yaw_rad and velocity vel_ned_m_s
        (rotors at hover speed above ground; on the ground at rest): a trial starts
        (ClosedLoop.restart: healthy, the scenario's faults re-armed, its clock at 0)."""
        key = (tuple(pos_ned_m), yaw_rad, tuple(vel_ned_m_s))
        if self.sim_us == self.reset_us and key == self._last_reset:
            # the same reset again within its period (a duplicated or retried datagram): it is
            # done already, and doing it again would undo a 31013 that came in between
            return mavlink.MAV_RESULT_ACCEPTED
        self._last_reset, self._last_reset_acc = key, None
        self.restart(start_state(self.model, pos_ned_m, yaw_rad, vel_ned_m_s))
        for streams in self.streams.values():   # recorded samples at fixed times of the trial
            streams.restart_requested(self.sim_us)
        self.navigator.hold_at(self.state.pos_ned_m, yaw_rad)   # the payload's: the vehicle's
        self.notify(C.SEVERITY_INFO, f"Vehicle reset to N{pos_ned_m[0]:.2f} E{pos_ned_m[1]:.2f}"
                    f" D{pos_ned_m[2]:.2f}")
        return mavlink.MAV_RESULT_ACCEPTED

    def reset_acceleration(self, acc_ned_m_s2) -> int:
        """After a reset in the air: tilt the vehicle and set its rotors so that it is already
        accelerating at acc_ned_m_s2 (the reference's flat-output attitude and thrust), as if
        it had been flying the reference (MAV_CMD_USER_4, docs/architecture.md "Reset")."""
        if self.lockstep.active and self.sim_us != self.reset_us:
            # in lockstep it belongs to a reset of this very period: one that came first (its
            # datagrams reordered on the way) would tilt a state the reset then replaces
            self.notify(C.SEVERITY_WARNING, "Reset acceleration refused: no reset in this "
                        "lockstep period (send 31013 right after its 31010)")
            return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        acc = tuple(acc_ned_m_s2)
        if self.sim_us == self.reset_us and acc == self._last_reset_acc:
            # the same one again in its period (a duplicated or retried datagram): done already,
            # and tilting the tilted state again is not bit for bit the same state
            return mavlink.MAV_RESULT_ACCEPTED
        state = accelerating(self.model, self.state, acc_ned_m_s2)
        if state is None:   # on the ground, upside down or beyond the motors' thrust
            return mavlink.MAV_RESULT_DENIED
        if self.payload is not None:   # the payload stays put; the cable along the thrust axis
            state, self.payload = self.hang_payload(state, self.payload.pos_ned_m)
        self.state = state
        self.est = self.faults.measure(self.state, self.sim_us * 1e-6)
        self.onboard.reset()
        self._last_reset_acc = acc
        return mavlink.MAV_RESULT_ACCEPTED
