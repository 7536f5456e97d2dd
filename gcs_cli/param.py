"""Parameters of the plant (compid 1) or the offboard computer (compid 191) over PARAM_*."""
from __future__ import annotations

import struct
import time

from gcs_cli.args import EXIT_USAGE
from gcs_cli.connection import OFFBOARD_COMPID, PLANT_COMPID, GcsError, Vehicle, mavlink

COMPONENTS = {"plant": PLANT_COMPID, "offboard": OFFBOARD_COMPID}
LIST_TIMEOUT_S = 3.0   # a component's whole list, for a did-you-mean (the plant's: ~0.1 s)
INT32, REAL32 = 6, 9
PARAM_ERRORS = {1: "does not exist", 2: "value out of range", 3: "permission denied",
                5: "read only", 6: "type unsupported", 7: "type mismatch"}


class ParamError(GcsError):
    """The vehicle did not answer, or refused a value (exit 1)."""


class UnknownParamError(ParamError):
    """The component has no parameter of that name (exit 2: a bad name)."""

    exit_code = EXIT_USAGE


class BadValueError(ParamError):
    """A value of the wrong type for the parameter (exit 2: a bad value)."""

    exit_code = EXIT_USAGE


def _value(msg) -> float | int:
    if msg.param_type == INT32:  # PX4 sends INT32 bytewise in the float field
        return struct.unpack("<i", struct.pack("<f", msg.param_value))[0]
    return msg.param_value


def _pid(msg) -> str:
    pid = msg.param_id
    return (pid.decode(errors="replace") if isinstance(pid, bytes) else pid).rstrip("\x00")


def _frame(msg) -> tuple[int, int, int]:
    """(system, component, MAVLink sequence number): the same for every copy of one frame (a
    datagram duplicated or delayed on the way), different for the next frame of its sender
    (but for a wrap of the 8-bit sequence, which costs a retry where it matters)."""
    return msg.get_srcSystem(), msg.get_srcComponent(), msg.get_seq()


def _wait_value_or_error(vehicle: Vehicle, name: str, compid: int, timeout_s: float):
    def mine(m):
        return m.get_srcComponent() == compid and _pid(m) == name
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = vehicle.recv(["PARAM_VALUE", "PARAM_ERROR"], deadline - time.monotonic(), mine)
        if m is None:
            break
        if m.get_type() == "PARAM_ERROR":
            error = UnknownParamError if m.error == mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST \
                else ParamError
            raise error(f"{name}: {PARAM_ERRORS.get(m.error, f'error {m.error}')}")
        return m
    return None


def _unknown(vehicle: Vehicle, name: str, compid: int,
             known: list[str] | None = None) -> UnknownParamError:
    """UnknownParamError for name, with a did-you-mean from the component's own list (known,
    or asked for now)."""
    from mavcore.model.trajectories.fields import did_you_mean
    if known is None:
        try:
            known = sorted(list_all(vehicle, compid, timeout_s=LIST_TIMEOUT_S))
        except ParamError:
            known = []
    label = {v: k for k, v in COMPONENTS.items()}.get(compid, "component")
    return UnknownParamError(f"{name}: no such parameter on the {label} (compid {compid})"
                             f"{did_you_mean(name, known)}")


# Requests are sent again when no answer comes within PARAM_WAIT_S (MAVLink's parameter
# protocol: PARAM_REQUEST_READ and PARAM_SET are idempotent), so a lossy link costs a retry,
# not the command: 5 s before "no answer", as 5 x 1 s was, and a round trip lost 34 % of the
# time (10 % each way on the GCS and API links, to the offboard) fails all ten 2e-5 of the time
PARAM_ATTEMPTS = 10
PARAM_WAIT_S = 0.5


def _read(vehicle: Vehicle, name: str, compid: int):
    """The PARAM_VALUE of name (PARAM_REQUEST_READ, sent again while nothing answers)."""
    for _ in range(PARAM_ATTEMPTS):
        vehicle.conn.mav.param_request_read_send(vehicle.sysid, compid, name.encode(), -1)
        try:
            m = _wait_value_or_error(vehicle, name, compid, PARAM_WAIT_S)
        except UnknownParamError:
            raise _unknown(vehicle, name, compid) from None
        if m is not None:
            return m
    raise ParamError(f"no answer for parameter {name} from component {compid}")


def get(vehicle: Vehicle, name: str, compid: int = PLANT_COMPID) -> float | int:
    return _value(_read(vehicle, name, compid))


def check_name(vehicle: Vehicle, name: str, compid: int = PLANT_COMPID) -> float | int:
    """The current value of parameter name, asked of the component (PARAM_REQUEST_READ), to
    check a name before it is needed. UnknownParamError with a did-you-mean for a name the
    component does not have: it says so (PARAM_ERROR), or, as PX4, stays silent and lists its
    parameters (PARAM_REQUEST_LIST) without it. ParamError when nothing answers at all."""
    try:
        return get(vehicle, name, compid)
    except UnknownParamError:
        raise
    except ParamError as silent:
        try:
            known = list_all(vehicle, compid, timeout_s=LIST_TIMEOUT_S)
        except ParamError:
            raise silent from None      # nobody there
        if name in known:
            raise silent from None      # it exists, its value did not come
        raise _unknown(vehicle, name, compid, sorted(known)) from None


def _same_on_the_wire(a: float, b: float) -> bool:
    """Two PARAM_VALUE.param_value fields alike bit for bit as float32 (an INT32's bytes too)."""
    try:
        return struct.pack("<f", a) == struct.pack("<f", b)
    except (OverflowError, struct.error):
        return False


def set_(vehicle: Vehicle, name: str, value: str | float, compid: int = PLANT_COMPID):
    """Set by name; the type comes from the vehicle's current value (as MAVProxy does).
    Both the read and the set are sent again (PARAM_ATTEMPTS times) while nothing answers."""
    current = _read(vehicle, name, compid)
    ptype = current.param_type
    try:
        number = float(value)
        if ptype == INT32:   # "3" or "3.0"; not 2.5, nor beyond 32 bits
            if not number.is_integer() or not -2 ** 31 <= number < 2 ** 31:
                raise ValueError(value)
            number = int(number)
    except (TypeError, ValueError):
        raise BadValueError(f"{name} is {'an integer' if ptype == INT32 else 'a number'}; "
                            f"got {value!r}") from None
    wire = struct.unpack("<f", struct.pack("<i", number))[0] if ptype == INT32 else number
    if _same_on_the_wire(current.param_value, wire):
        # Nothing to set: the value is there to the wire's float32. Sending it anyway would
        # store the float32 where the component may keep its own double (a default such as
        # 2 pi / 10), and whether that happened would depend on the link: a set lost and then
        # confirmed by a copy of an earlier answer (duplicated, late, or one of two answers to
        # a read sent twice) carries the very same value. Not sending makes the outcome the
        # same on every link (docs/reliability.md).
        return _value(current)
    last = None
    # A copy of the read's answer (a duplicated or late datagram) is not the set's: it carries
    # the old value, which the confirmation's tolerance below could still take for the new one
    # when the two lie within it (docs/reliability.md).
    read = _frame(current)
    for _ in range(PARAM_ATTEMPTS):
        vehicle.conn.mav.param_set_send(vehicle.sysid, compid, name.encode(), wire, ptype)
        deadline = time.monotonic() + PARAM_WAIT_S
        while time.monotonic() < deadline:   # a late echo of the earlier read may come first
            m = _wait_value_or_error(vehicle, name, compid, deadline - time.monotonic())
            if m is None:
                break
            if _frame(m) == read:
                continue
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
