"""Parameters of the plant (compid 1) or the offboard computer (compid 191) over PARAM_*."""
from __future__ import annotations

import struct
import time

from gcs_cli.connection import OFFBOARD_COMPID, PLANT_COMPID, GcsError, Vehicle

COMPONENTS = {"plant": PLANT_COMPID, "offboard": OFFBOARD_COMPID}
INT32, REAL32 = 6, 9
PARAM_ERRORS = {1: "does not exist", 2: "value out of range", 3: "permission denied",
                5: "read only", 6: "type unsupported", 7: "type mismatch"}


class ParamError(GcsError):
    pass


def _value(msg) -> float | int:
    if msg.param_type == INT32:  # PX4 sends INT32 bytewise in the float field
        return struct.unpack("<i", struct.pack("<f", msg.param_value))[0]
    return msg.param_value


def _pid(msg) -> str:
    pid = msg.param_id
    return (pid.decode(errors="replace") if isinstance(pid, bytes) else pid).rstrip("\x00")


def _wait_value_or_error(vehicle: Vehicle, name: str, compid: int, timeout_s: float):
    def mine(m):
        return m.get_srcComponent() == compid and _pid(m) == name
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = vehicle.recv(["PARAM_VALUE", "PARAM_ERROR"], deadline - time.monotonic(), mine)
        if m is None:
            break
        if m.get_type() == "PARAM_ERROR":
            raise ParamError(f"{name}: {PARAM_ERRORS.get(m.error, f'error {m.error}')}")
        return m
    return None


def get(vehicle: Vehicle, name: str, compid: int = PLANT_COMPID) -> float | int:
    for _ in range(3):
        vehicle.conn.mav.param_request_read_send(vehicle.sysid, compid, name.encode(), -1)
        m = _wait_value_or_error(vehicle, name, compid, 1.0)
        if m is not None:
            return _value(m)
    raise ParamError(f"no answer for parameter {name} from component {compid}")


def set_(vehicle: Vehicle, name: str, value: str | float, compid: int = PLANT_COMPID):
    """Set by name; the type comes from the vehicle's current value (as MAVProxy does)."""
    vehicle.conn.mav.param_request_read_send(vehicle.sysid, compid, name.encode(), -1)
    current = _wait_value_or_error(vehicle, name, compid, 1.5)
    if current is None:
        raise ParamError(f"no answer for parameter {name} from component {compid}")
    ptype = current.param_type
    try:
        number = int(value) if ptype == INT32 else float(value)
    except ValueError:
        raise ParamError(f"{name} is {'an integer' if ptype == INT32 else 'a number'}; "
                         f"got {value!r}") from None
    wire = struct.unpack("<f", struct.pack("<i", number))[0] if ptype == INT32 else number
    vehicle.conn.mav.param_set_send(vehicle.sysid, compid, name.encode(), wire, ptype)
    last = None
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:   # a late echo of the earlier read may come first
        m = _wait_value_or_error(vehicle, name, compid, deadline - time.monotonic())
        if m is None:
            break
        last = _value(m)
        if (last == number if ptype == INT32 else
                abs(last - number) <= 1e-6 * max(1.0, abs(number))):
            return last
    if last is None:
        raise ParamError(f"no confirmation for {name}")
    raise ParamError(f"{name} is still {last} (the vehicle did not take {number})")


def list_all(vehicle: Vehicle, compid: int = PLANT_COMPID, timeout_s: float = 10.0):
    """{name: value} of every parameter (PARAM_REQUEST_LIST, missing indices re-requested)."""
    vehicle.conn.mav.param_request_list_send(vehicle.sysid, compid)
    got: dict[int, tuple[str, float]] = {}
    count = None
    deadline = time.monotonic() + timeout_s
    quiet_since = time.monotonic()
    while time.monotonic() < deadline:
        m = vehicle.recv("PARAM_VALUE", 0.3, lambda m: m.get_srcComponent() == compid)
        if m is not None:
            count = m.param_count
            got[m.param_index] = (_pid(m), _value(m))
            quiet_since = time.monotonic()
            if len(got) >= count:
                break
        elif count is not None and time.monotonic() - quiet_since > 1.0:
            for idx in [i for i in range(count) if i not in got][:10]:
                vehicle.conn.mav.param_request_read_send(vehicle.sysid, compid, b"", idx)
            quiet_since = time.monotonic()
    if count is None:
        raise ParamError(f"component {compid} sent no parameters: is it running?")
    if len(got) < count:
        raise ParamError(f"only {len(got)} of {count} parameters arrived")
    return dict(sorted(got[i] for i in range(count)))
