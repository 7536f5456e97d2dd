"""Acceptance: MAVLink 2 signing on the plant's links, as PX4 does it
(src/modules/mavlink/mavlink_sign_control.cpp, MAV_SIGN_CFG; sitl_plant/firmware/
sign_control.py): a client signing with the vehicle's key (pymavlink's own `setup_signing`, or
MAVProxy's `signing setup`) controls it; an unsigned one cannot arm it, set a parameter or send
setpoints, and every refused frame is counted; a replayed signed frame is refused, on its own
link and on the other; a signed lockstep campaign gives the unsigned campaign's metrics.
Real processes on loopback; waits are bounded.
"""
from __future__ import annotations

import socket
import sys
import time

import pytest
from pymavlink import mavutil

from helpers.link import MAV, command, heartbeat, result
from helpers.process import gcs, run_client
from mavcore import signing
from helpers.mavproxy import MAVPROXY, MavProxySession
from helpers.campaign import CAMPAIGN, campaign_id, demo_gains, export

KEY = bytes(range(100, 132))
ARM = MAV.MAV_CMD_COMPONENT_ARM_DISARM
NAME = "COM_DISARM_PRFLT"      # a float parameter, default 10
Q_LEVEL = (1.0, 0.0, 0.0, 0.0)


def key_file(tmp_path, secret: bytes = KEY):
    path = tmp_path / "signing.key"
    path.write_bytes(secret)
    return path


def sign(peer, secret: bytes = KEY, link_id: int = 7) -> None:
    """pymavlink's signing API, as a user's client would call it."""
    peer.conn.setup_signing(secret, sign_outgoing=True, link_id=link_id,
                            allow_unsigned_callback=lambda _mav, msg_id:
                            msg_id in signing.UNSIGNED_ACCEPTED)


def setpoints(peer, seconds: float) -> int:
    """SET_ATTITUDE_TARGET at 20 Hz (level, low thrust), the lockstep fast path's message;
    how many were sent."""
    end, sent = time.monotonic() + seconds, 0
    while time.monotonic() < end:
        peer.mav.set_attitude_target_send(0, 1, 1, 0x07, Q_LEVEL, 0, 0, 0, 0.2)
        sent += 1
        time.sleep(0.05)
    return sent


def param(peer, name: str = NAME):
    peer.mav.param_request_read_send(1, 1, name.encode(), -1)
    msg = peer.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == name)
    assert msg is not None, f"no PARAM_VALUE {name}"
    return msg.param_value


def rx_reject(peer, at_least: int = 0) -> int:
    """The plant's refused-input counter (1 Hz), once it reaches at_least (3 s at most)."""
    msg = peer.wait("NAMED_VALUE_INT", 3.0,
                    lambda m: m.name == "RX_REJECT" and m.value >= at_least)
    assert msg is not None, f"RX_REJECT did not reach {at_least}"
    return msg.value


def told(plant, link: str, timeout_s: float = 3.0) -> None:
    """The plant sent its one STATUSTEXT about refused frames to link (its log records what it
    sends; the text itself is one UDP datagram on a busy link, which a loaded machine may drop
    at the receiver, and it is sent once)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        lines = plant.log_file.read_text().splitlines() if plant.log_file.exists() else []
        if any("STATUSTEXT 4 Refused unsigned" in line and f"(to the {link} link)" in line
               for line in lines):
            return
        time.sleep(0.1)
    pytest.fail(f"no STATUSTEXT about refused frames to the {link} link")


@pytest.fixture
def signed_plant(sitl_plant_factory, tmp_path):
    return sitl_plant_factory(extra_args=["--signing-key", str(key_file(tmp_path))])


def test_signed_client_controls_the_plant_and_an_unsigned_one_cannot(signed_plant,
                                                                     mavlink_peer):
    signed = mavlink_peer(signed_plant.gcs_url)
    unsigned = mavlink_peer(signed_plant.api_url, source_system=254, source_component=190)
    sign(signed)
    hb = heartbeat(signed)   # the plant signs everything, each link with its own link id
    assert hb is not None and hb.get_signed() and hb.get_link_id() == 0

    # unsigned: arm, a parameter, setpoints (fast path and pymavlink path): none acted on
    unsigned.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert command(unsigned, ARM, 1, timeout_s=1.5) is None        # refused: no ack at all
    told(signed_plant, "api")
    unsigned.mav.param_set_send(1, 1, NAME.encode(), 3.0, MAV.MAV_PARAM_TYPE_REAL32)
    assert param(signed) == 10.0
    assert result(command(signed, MAV.MAV_CMD_DO_SET_MODE, 1, 6, 0)) == \
        MAV.MAV_RESULT_ACCEPTED                       # OFFBOARD: taken while disarmed
    sent = setpoints(unsigned, 0.6)
    unsigned.mav.set_position_target_local_ned_send(0, 1, 1, MAV.MAV_FRAME_LOCAL_NED, 0x9F8,
                                                    0, 0, -2, 0, 0, 0, 0, 0, 0, 0, 0)
    # the unsigned stream is no offboard signal: arming in OFFBOARD is denied
    assert result(command(signed, ARM, 1)) == MAV.MAV_RESULT_TEMPORARILY_REJECTED
    rx_reject(unsigned, 4 + sent)        # heartbeat, arm, parameter, position, attitudes

    # signed: the same requests are obeyed
    setpoints(signed, 0.6)
    assert result(command(signed, ARM, 1)) == MAV.MAV_RESULT_ACCEPTED
    signed.mav.param_set_send(1, 1, NAME.encode(), 5.0, MAV.MAV_PARAM_TYPE_REAL32)
    assert signed.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == NAME) .param_value == 5.0
    assert result(command(signed, ARM, 0)) == MAV.MAV_RESULT_ACCEPTED


def test_a_replayed_signed_frame_is_refused_on_either_link(signed_plant, mavlink_peer):
    peer = mavlink_peer(signed_plant.gcs_url)
    sign(peer)
    mav = peer.mav
    first = mav.param_set_encode(1, 1, NAME.encode(), 4.0, MAV.MAV_PARAM_TYPE_REAL32).pack(mav)
    peer.send_raw(first)
    assert peer.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == NAME).param_value == 4.0
    mav.param_set_send(1, 1, NAME.encode(), 6.0, MAV.MAV_PARAM_TYPE_REAL32)
    assert peer.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == NAME).param_value == 6.0
    before = rx_reject(peer)
    peer.send_raw(first)                                     # the same bytes again: a replay
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as other:   # and on the API link
        other.sendto(first, ("127.0.0.1", signed_plant.api_bind_port))
    rx_reject(peer, before + 2)                              # both refused and counted
    assert param(peer) == 6.0


@pytest.mark.skipif(MAVPROXY is None, reason="unreachable: MAVProxy is a test dependency")
def test_mavproxy_signing_setup_provisions_the_plant_and_controls_it(sitl_plant_factory,
                                                                     mavlink_peer, tmp_path):
    path = tmp_path / "provisioned.key"        # missing: the plant starts unprovisioned
    plant = sitl_plant_factory(extra_args=["--signing-key", str(path)])
    session = MavProxySession(plant.gcs_url, tmp_path)
    try:
        session.expect(r"Detected vehicle 1:1 on link", 20.0)
        session.send("signing setup correct-horse")
        session.expect(r"MAVLink signing key set", 10.0)     # the plant's STATUSTEXT
        stored = signing.read_key_file(path)                # written as PX4 writes it
        assert stored.secret == signing.passphrase_key("correct-horse")
        assert path.stat().st_size == signing.RECORD_LEN
        session.send("arm throttle")
        session.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 10.0)
        session.expect(r"(?:^|\s)ARMED$", 5.0)
        unsigned = mavlink_peer(plant.api_url, source_system=254, source_component=190)
        unsigned.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert command(unsigned, ARM, 0, timeout_s=1.5) is None    # cannot disarm it
        session.send("disarm")
        session.expect(r"COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", 10.0)
    finally:
        session.close()


def test_signed_lockstep_campaign_gives_the_unsigned_metrics(tmp_path):
    key = key_file(tmp_path)
    docs = {}
    for kind, extra in (("unsigned", []), ("signed", ["--signing-key", str(key)])):
        store = tmp_path / kind
        out = gcs(*CAMPAIGN, "--set", "duration_s=3", "--iterations", "2", *demo_gains(),
                  "--store", store, *extra)
        assert out.returncode == 0, out.stdout + out.stderr
        docs[kind] = export(store, campaign_id(out.stdout))
    metrics = {kind: [it["metrics"] for it in doc["iterations"]] for kind, doc in docs.items()}
    assert len(metrics["signed"]) == 2 and metrics["signed"] == metrics["unsigned"]
    tlog = mavutil.mavlink_connection(docs["signed"]["iterations"][0]["tlog_path"])
    frames = []
    while (msg := tlog.recv_match()) is not None and len(frames) < 200:
        frames.append(msg.get_msgbuf())
    tlog.close()
    assert frames and all(f[2] & signing.IFLAG_SIGNED for f in frames)   # the GCS's too


def test_bad_key_files_are_one_line_errors_with_the_fix(tmp_path):
    bad = tmp_path / "bad.key"
    bad.write_bytes(b"short")
    out = gcs("status", "--signing-key", bad, "--timeout", "0.2")
    assert out.returncode == 3 and out.stderr.count("\n") == 1, out.stderr
    assert "has 5 bytes" in out.stderr and "head -c 32 /dev/urandom" in out.stderr
    out = gcs("--signing-key", tmp_path / "none.key", "status", "--timeout", "0.2")
    assert out.returncode == 3 and "not found" in out.stderr, out.stderr
    for module in ("sitl_plant.cli", "offboard.cli"):   # their bad-argument exit, 2
        out = run_client([sys.executable, "-m", module, "--signing-key", str(bad),
                          "--duration", "0.1"], 30.0)
        assert out.returncode == 2 and "has 5 bytes" in out.stderr, (module, out.stderr)
