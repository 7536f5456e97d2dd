"""Local NED <-> WGS-84 about a fixed home, and the simulated battery. Pure."""
from __future__ import annotations

import math
from typing import NamedTuple

EARTH_RADIUS_M = 6371000.0
# PX4 SIH's default home (src/modules/simulation/simulator_sih/sih_params.c).
DEFAULT_HOME = (47.397742, 8.545594, 489.4)


class Geo:
    """Flat-earth (equirectangular) projection about home, fine for SITL flight distances."""

    def __init__(self, lat_deg: float, lon_deg: float, alt_m: float):
        if not (-90 < lat_deg < 90 and -180 <= lon_deg <= 180 and math.isfinite(alt_m)):
            raise ValueError(f"home {lat_deg},{lon_deg},{alt_m}: latitude must be in (-90, 90),"
                             " longitude in [-180, 180], altitude finite")
        self.lat_deg, self.lon_deg, self.alt_m = lat_deg, lon_deg, alt_m
        self.lat_e7, self.lon_e7 = int(round(lat_deg * 1e7)), int(round(lon_deg * 1e7))
        self.alt_mm = int(round(alt_m * 1000))
        self._cos_lat = math.cos(math.radians(lat_deg))

    def to_global(self, pos_ned_m) -> tuple[int, int, int]:
        """(lat degE7, lon degE7, alt mm AMSL) of a local NED position."""
        lat = self.lat_deg + math.degrees(pos_ned_m[0] / EARTH_RADIUS_M)
        lon = self.lon_deg + math.degrees(pos_ned_m[1] / (EARTH_RADIUS_M * self._cos_lat))
        return int(lat * 1e7), int(lon * 1e7), int((self.alt_m - pos_ned_m[2]) * 1000)

    def to_local(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float,
                                                                                float]:
        north = math.radians(lat_deg - self.lat_deg) * EARTH_RADIUS_M
        east = math.radians(lon_deg - self.lon_deg) * EARTH_RADIUS_M * self._cos_lat
        return north, east, self.alt_m - alt_m


class BatteryState(NamedTuple):
    voltage_v: float
    current_a: float
    consumed_mah: float
    remaining: float     # 0..1


def battery_step(b: BatteryState, mean_motor_cmd: float, dt_s: float, cells: int,
                 capacity_mah: float, forced_empty: bool = False) -> BatteryState:
    """A simple LiPo: current grows with throttle, voltage sags with charge and load."""
    current = 0.3 + 25.0 * mean_motor_cmd ** 1.5
    consumed = b.consumed_mah + current * dt_s / 3.6
    remaining = 0.0 if forced_empty else max(0.0, 1.0 - consumed / capacity_mah)
    voltage = cells * (3.5 + 0.7 * remaining) - 0.01 * current
    return BatteryState(voltage, current, consumed, remaining)
