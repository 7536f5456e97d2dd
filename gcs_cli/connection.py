"""The one connection seam of the ground station: a pymavlink connection from a URL.

`mavutil.mavlink_connection(url)` picks the transport from the URL (udpin:, udpout:, tcp:, a
.tlog file), so recorded flights replay through the same code, as pymavlink's own tools treat a
.tlog like a link. The GCS identifies as
sysid 255 / compid 190 (MAV_COMP_ID_MISSIONPLANNER), as QGroundControl and MAVSDK do.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink picks its dialect: PX4 speaks v2

from pymavlink import mavutil  # noqa: E402

# OFFBOARD_COMPID, PLANT_COMPID: gcs_cli's names for them
from mavcore.statustext import Joiner  # noqa: E402
from mavcore.wire import MAV_RESULT_CANCELLED, OFFBOARD_COMPID, PLANT_COMPID  # noqa: E402,F401

# The dialect mavutil loaded (MAVLink 2): the GCS's source of pymavlink's enum names.
mavlink = mavutil.mavlink

DEFAULT_URL = "udpin:0.0.0.0:14550"   # where PX4 SITL's GCS link sends, as QGC listens
GCS_SYSID, GCS_COMPID = 255, mavlink.MAV_COMP_ID_MISSIONPLANNER

# MAV_RESULT value -> its name without the prefix ("DENIED"), for messages to a person
_RESULT_NAMES = {value: entry.name.removeprefix("MAV_RESULT_")
                 for value, entry in mavlink.enums["MAV_RESULT"].items()
                 if not entry.name.endswith("_ENUM_END")}
_RESULT_NAMES.setdefault(MAV_RESULT_CANCELLED, "CANCELLED")


def result_name(result: int) -> str | int:
    """The MAV_RESULT's name ("TEMPORARILY_REJECTED"), or the number itself if unknown."""
    return _RESULT_NAMES.get(result, result)


class GcsError(Exception):
    """A ground-station failure with a message for a person: what happened and the fix."""


@dataclass
class Vehicle:
    """A connected vehicle: the link and the ids to address."""

    conn: object
    url: str
    sysid: int
    last_statustext: str = ""
    last_heartbeat: object = None   # the vehicle's (compid 1) newest HEARTBEAT seen by connect
    texts: Joiner = field(default_factory=Joiner)   # chunked STATUSTEXTs, joined per sender
    command_texts: list = field(default_factory=list)   # (compid, text) during the last command

    def text_of(self, msg) -> str:
        """The whole text a STATUSTEXT belongs to, as far as its chunks have arrived (MAVLink 2
        sends a text longer than 50 characters in chunks: mavcore/statustext.py)."""
        return self.texts.add_message(msg)[0]

    def send_command(self, command: int, *params: float, compid: int = PLANT_COMPID,
                     confirmation: int = 0) -> None:
        """COMMAND_LONG; confirmation counts the retransmissions of one command (MAVLink's
        command protocol: 0 the first, +1 each resend)."""
        p = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(self.sysid, compid, command, confirmation & 0xFF, *p)

    def command(self, command: int, *params: float, compid: int = PLANT_COMPID,
                timeout_s: float = 1.5, retries: int = 6, on_progress=None) -> int:
        """Send COMMAND_LONG and wait for its final ack (IN_PROGRESS extends the wait, as
        MAVSDK does), sent again after timeout_s without one, retries times in all (9 s
        before "no COMMAND_ACK", as 3 x 3 s was; a round trip lost at 10 % loss each way on
        two links, 34 %, fails all six 0.15 % of the time). Returns MAV_RESULT; raises
        GcsError when nothing answers. The
        STATUSTEXTs that came meanwhile are in last_statustext (the newest, its chunks joined)
        and command_texts ((compid, text) of each whole one)."""
        self.last_statustext = ""
        self.command_texts = []
        for attempt in range(retries):
            self.send_command(command, *params, compid=compid)
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                ack = self.conn.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True,
                                           timeout=0.1)
                if ack is not None and ack.get_type() == "STATUSTEXT":
                    # the reason PX4 gives before a refusal, its chunks joined
                    text, whole = self.texts.add_message(ack)
                    self.last_statustext = text
                    if whole:
                        self.command_texts.append((ack.get_srcComponent(), text))
                    continue
                if ack is None or ack.command != command or ack.get_srcComponent() != compid:
                    continue
                if ack.result == mavlink.MAV_RESULT_IN_PROGRESS:
                    if on_progress is not None:
                        on_progress(ack.progress)
                    deadline = time.monotonic() + max(timeout_s, 3.0)
                    continue
                return ack.result
        raise GcsError(f"no COMMAND_ACK for command {command} from component {compid} after "
                       f"{retries} tries: is the "
                       f"{'offboard process' if compid == OFFBOARD_COMPID else 'vehicle'}"
                       " running and connected?")

    def recv_text(self, timeout_s: float = 1.0, predicate=None) -> str:
        """The next whole STATUSTEXT (predicate on its messages) within timeout_s: its chunks
        joined; as much of it as arrived if the rest does not come in time; "" if none."""
        deadline = time.monotonic() + timeout_s
        text = ""
        while (remaining := deadline - time.monotonic()) > 0:
            msg = self.recv("STATUSTEXT", remaining, predicate)
            if msg is None:
                break
            text, done = self.texts.add_message(msg)
            if done:
                break
        return text

    def recv(self, types, timeout_s: float = 1.0, predicate=None):
        """Next message of the given type(s) (and predicate) within timeout_s, or None."""
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            msg = self.conn.recv_match(type=types, blocking=True, timeout=min(remaining, 0.2))
            if msg is not None and (predicate is None or predicate(msg)):
                return msg

    def close(self) -> None:
        self.conn.close()


# MAVLink 2 signing for every connection this process opens and every pair it spawns
# (`--signing-key FILE`, use_signing_key): the key file's path and its key.
_signing: tuple[str, object] | None = None


def add_signing_argument(p, dest: str = "signing_key") -> None:
    """`--signing-key FILE` on a parser (gcs_cli/cli.py: global, and on each connecting
    command; a subcommand's own dest differs, or its default would hide the global one)."""
    p.add_argument("--signing-key", dest=dest, metavar="FILE",
                   help="MAVLink 2 signing key file (32 bytes, or PX4's 40): sign every "
                        "message and accept only signed ones; a spawned plant and offboard get "
                        "it too (docs/reliability.md, Signing)")


def use_signing_key(path: str | None) -> None:
    """Sign with the key in path from now on (None: no signing). Raises FilesError (exit 3)
    naming the fix for a file that cannot be used."""
    global _signing
    if path is None:
        _signing = None
        return
    from gcs_cli.args import FilesError
    from mavcore.signing import KeyFileError, read_key_file
    try:
        key = read_key_file(path)
    except KeyFileError as exc:
        raise FilesError(str(exc)) from None
    if key is None:
        raise FilesError(f"signing key file {path!r} holds a blank key (zeros: signing off); "
                         "make a key with `head -c 32 /dev/urandom > FILE`")
    _signing = (os.path.abspath(path), key)


def signing_key_path() -> str | None:
    """The key file in use (use_signing_key), for the processes a command spawns."""
    return _signing[0] if _signing else None


def _enable_signing(conn) -> None:
    """conn signs everything and accepts only frames signed with the key (and the unsigned
    messages PX4 accepts: mavcore.signing.UNSIGNED_ACCEPTED), with mavcore.signing's checks."""
    from mavcore import signing
    key = _signing[1]
    mav = conn.mav
    mav.signing = signing.Signing(key.secret, 0, key.timestamp,
                                  allow_unsigned=lambda _mav, msg_id:
                                  msg_id in signing.UNSIGNED_ACCEPTED)
    mav.check_signature = lambda buf, _sys, _comp: signing.verify(mav.signing, buf)


def connect(url: str = DEFAULT_URL, timeout_s: float = 5.0) -> Vehicle:
    """Open url and wait for an autopilot HEARTBEAT (compid 1). Raises GcsError with the fix.
    Signed when a key is in use (use_signing_key)."""
    try:
        conn = mavutil.mavlink_connection(url, source_system=GCS_SYSID,
                                          source_component=GCS_COMPID, autoreconnect=False)
    except Exception as exc:  # pymavlink raises many types for a bad URL or busy port
        raise GcsError(f"cannot open {url!r}: {exc}. Use a URL such as udpin:0.0.0.0:14550, "
                       "udpout:127.0.0.1:18570 or tcp:127.0.0.1:5760") from None
    if _signing is not None:
        _enable_signing(conn)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
        if hb is not None and hb.get_srcComponent() == PLANT_COMPID and \
                hb.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
            # Let the vehicle learn where we are (PX4 adopts the first peer it hears).
            conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                    mavlink.MAV_STATE_ACTIVE)
            return Vehicle(conn, url, hb.get_srcSystem(), last_heartbeat=hb)
    conn.close()
    hint = (" (a vehicle signing with another key is not heard: check --signing-key)"
            if _signing is not None else "")
    raise GcsError(f"no vehicle heartbeat on {url} within {timeout_s:g} s{hint}. Start one "
                   "with `sitl-plant` (it sends to 127.0.0.1:14550), or pass --connect URL")


def finite_or_none(v: float):
    return v if isinstance(v, (int, float)) and math.isfinite(v) else None
