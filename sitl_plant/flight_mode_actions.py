"""What the vehicle does for orbit and follow-me when asked over MAVLink
(sitl_plant/firmware/flight_modes_rx.py), ORBIT_EXECUTION_STATUS while it orbits, and the
standard modes protocol's AVAILABLE_MODES and CURRENT_MODE (mavcore/standard_modes.py).

A mixin of sitl_plant.simulator.Plant, as sitl_plant/vehicle_actions.py; the flight tasks
themselves are pure (sitl_plant/firmware/flight_tasks/). docs/flight-modes.md.
"""
from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from mavcore import standard_modes
from mavcore.px4_mode import Mode
from sitl_plant.firmware import commander as C

ORBIT_STATUS_INTERVAL_US = 500_000   # ORBIT_EXECUTION_STATUS at 2 Hz while orbiting


class FlightModeActions:
    _next_orbit_status_us = 0
    _current_mode_sent: tuple = ()

    def do_orbit(self, radius: float, speed: float, yaw_behaviour: float, lat: float,
                 lon: float, alt: float) -> int:
        """MAV_CMD_DO_ORBIT (COMMAND_LONG or COMMAND_INT, lat/lon in degrees, alt AMSL m):
        NaN keeps a value; refused on the ground (PX4 orbits only in the air)."""
        if not self.commander.armed or self.landed:
            self.notify(C.SEVERITY_CRITICAL, "Orbit denied: vehicle is not flying")
            return mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        if any(math.isinf(v) for v in (radius, speed, yaw_behaviour, lat, lon, alt)):
            self.reject("DO_ORBIT with an infinite parameter")
            return mavlink.MAV_RESULT_DENIED
        center = None
        if math.isfinite(lat) and math.isfinite(lon):
            if not (abs(lat) <= 90 and abs(lon) <= 180):
                return mavlink.MAV_RESULT_DENIED
            n, e, _ = self.geo.to_local(lat, lon, self.geo.alt_m)
            center = (n, e)
        down = self.geo.alt_m - alt if math.isfinite(alt) else None
        was_active = self.orbit.active and self.commander.mode is Mode.ORBIT
        if not was_active:
            self.orbit.stop()
        problem = self.orbit.command(radius, speed, yaw_behaviour, center, down, self.est)
        if problem:
            self.notify(C.SEVERITY_CRITICAL, f"Orbit denied: {problem}")
            if not was_active:
                self.orbit.stop()
            return mavlink.MAV_RESULT_DENIED
        if was_active:
            return mavlink.MAV_RESULT_ACCEPTED
        result = self.commander.request_mode(Mode.ORBIT, self.view())
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self.navigator.enter(Mode.ORBIT, self.est)
            self.commander.mode_changed = False
            self._next_orbit_status_us = self.sim_us
        else:
            self.orbit.stop()
        return result

    def follow_target_report(self, lat: float, lon: float, alt: float, vel) -> None:
        """One FOLLOW_TARGET: the target in the local frame (kept in every mode, as PX4's
        follow_target topic; flown in AUTO.FOLLOW_TARGET)."""
        self.follow.report(self.geo.to_local(lat, lon, alt), vel, self.sim_us)

    def send_available_modes(self, index: float, link) -> int:
        """MAV_CMD_REQUEST_MESSAGE of AVAILABLE_MODES: every mode (param2 0) or the Nth
        (PX4 streams/AVAILABLE_MODES.hpp request_message); FAILED past the list."""
        msgs = standard_modes.available_modes(int(round(index)) if math.isfinite(index) else 0)
        for m in msgs:
            link.send(m)
        return mavlink.MAV_RESULT_ACCEPTED if msgs else mavlink.MAV_RESULT_FAILED

    def send_flight_mode_telemetry(self) -> None:
        """CURRENT_MODE on every link at each mode change (besides its 0.5 Hz stream), and
        ORBIT_EXECUTION_STATUS on every link while orbiting (PX4 sends it from the orbit
        task's orbit_status topic): the signed radius, the centre and altitude (AMSL)."""
        c = self.commander
        if (c.mode, c.intended_mode) != self._current_mode_sent:
            self._current_mode_sent = (c.mode, c.intended_mode)
            for link in self.links:
                link.send(standard_modes.current_mode(c.mode, c.intended_mode))
        if self.commander.mode is not Mode.ORBIT or not self.orbit.active or \
                self.sim_us < self._next_orbit_status_us:
            return
        self._next_orbit_status_us = self.sim_us + ORBIT_STATUS_INTERVAL_US
        o = self.orbit
        lat_e7, lon_e7, alt_mm = self.geo.to_global((o.center_ne[0], o.center_ne[1], o.down_m))
        for link in self.links:
            link.send(link.mav.orbit_execution_status_encode(
                self.time_usec, o.radius_m, mavlink.MAV_FRAME_GLOBAL, lat_e7, lon_e7,
                alt_mm * 1e-3))
