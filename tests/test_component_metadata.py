"""QGroundControl's way to the parameter metadata (ComponentInformationManager.cc), with
pymavlink acting as QGC against a running plant: MAV_CMD_REQUEST_MESSAGE of COMPONENT_METADATA
to the autopilot, the general metadata file its mftp:// uri names read over MAVLink FTP (CRC as
announced), in it the parameter metadata's uri and CRC, that file read over FTP too, and in it
every parameter of the vehicle with its type, default and range (mavcore/component_metadata.py,
PX4 streams/COMPONENT_METADATA.hpp)."""
from __future__ import annotations

import json
import lzma
import struct
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from mavcore import component_metadata as CM
from mavcore.wire import (COMP_METADATA_TYPE_PARAMETER, COMPONENT_METADATA_CRC_EXTRA,
                          MSG_ID_COMPONENT_METADATA)
from mavcore.model.airframe import load_airframe
from sitl_plant.closed_loop import plant_params

HEADER = struct.Struct("<HBBBBBBI")       # mavlink.io "File Transfer Protocol" payload header
OPEN_RO, READ, TERMINATE, ACK = 4, 5, 1, 128
WAIT_S = 10.0


def _ftp(gcs, seq, opcode, data=b"", offset=0, size=None):
    """One FTP request to the autopilot and its answer (seq + 1): (opcode, data, offset)."""
    payload = HEADER.pack(seq, 0, opcode, len(data) if size is None else size, 0, 0, 0,
                          offset) + data
    for _ in range(3):                    # QGC's FTPManager retries a request on silence
        gcs.mav.file_transfer_protocol_send(0, 1, 1, payload.ljust(251, b"\0"))
        deadline = time.monotonic() + 1.0
        while (left := deadline - time.monotonic()) > 0:
            m = gcs.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=left)
            if m is None:
                break
            p = bytes(m.payload)
            rseq, _s, op, rsize, req, _b, _p, rofs = HEADER.unpack_from(p)
            if rseq == (seq + 1) & 0xFFFF and req == opcode:
                return op, p[12:12 + rsize], rofs
    raise AssertionError(f"no FTP answer to opcode {opcode}")


def _download(gcs, path: str) -> bytes:
    op, data, _ = _ftp(gcs, 0, OPEN_RO, path.encode())
    assert op == ACK, f"open {path}: NAK {data!r}"
    size, out, seq = struct.unpack("<I", data[:4])[0], bytearray(), 2
    while len(out) < size:
        op, data, ofs = _ftp(gcs, seq, READ, offset=len(out), size=239)
        assert op == ACK and ofs == len(out) and data, (op, data, ofs)
        out += data
        seq += 2
    _ftp(gcs, seq, TERMINATE)
    return bytes(out)


def _command(gcs, command, *params):
    gcs.mav.command_long_send(1, 1, command, 0, *params, *[0] * (7 - len(params)))
    deadline = time.monotonic() + WAIT_S
    got = []
    while time.monotonic() < deadline:
        m = gcs.recv_match(blocking=True, timeout=0.5)
        if m is None:
            continue
        got.append(m)
        if m.get_type() == "COMMAND_ACK" and m.command == command:
            return m.result, got
    raise AssertionError(f"no COMMAND_ACK for {command}")


def test_qgc_finds_the_parameter_metadata_through_component_metadata(sitl_plant):
    gcs = mavutil.mavlink_connection(sitl_plant.gcs_url, source_system=255,
                                     source_component=mavlink.MAV_COMP_ID_MISSIONPLANNER)
    CM.register()            # QGC's dialect has COMPONENT_METADATA; pymavlink 2.4.50's not
    try:
        assert gcs.wait_heartbeat(timeout=WAIT_S) is not None
        result, got = _command(gcs, mavlink.MAV_CMD_REQUEST_MESSAGE, MSG_ID_COMPONENT_METADATA)
        assert result == mavlink.MAV_RESULT_ACCEPTED
        (meta,) = [m for m in got if m.get_type() == "COMPONENT_METADATA"]
        assert meta.get_srcComponent() == 1 and meta.time_boot_ms > 0
        comp, path = CM.parse_mftp(meta.uri)
        assert (comp, path) == (None, "etc/extras/component_general.json.xz"), meta.uri

        general = _download(gcs, path)
        assert CM.file_crc(general) == meta.file_crc
        doc = json.loads(lzma.decompress(general))
        assert doc["version"] == 1
        (param_type,) = [t for t in doc["metadataTypes"]
                         if t["type"] == COMP_METADATA_TYPE_PARAMETER]
        assert "fileCrc" in param_type            # QGC ignores a type without it
        comp, path = CM.parse_mftp(param_type["uri"])
        assert comp is None and path == "etc/extras/parameters.json.xz"

        blob = _download(gcs, path)
        assert CM.file_crc(blob) == param_type["fileCrc"]
        params = {p["name"]: p for p in json.loads(lzma.decompress(blob))["parameters"]}
        assert set(params) == set(plant_params(load_airframe("x500")).names)
        takeoff = params["MIS_TAKEOFF_ALT"]
        assert (takeoff["type"], takeoff["default"]) == ("Float", 2.5)
        assert takeoff["min"] < takeoff["default"] < takeoff["max"]
        assert params["MAV_SYS_ID"]["type"] == "Int32"

        # sent on request only, as PX4's: no stream of it to ask for
        result, _ = _command(gcs, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                             MSG_ID_COMPONENT_METADATA, 1e6)
        assert result == mavlink.MAV_RESULT_FAILED
    finally:
        gcs.close()


def test_component_metadata_packs_as_mavlinks_definition():
    """The CRC extra is MAVLink's for the message's fields (pymavlink's own generator), and a
    packed message decodes back through pymavlink."""
    from pymavlink.generator import mavparse
    import tempfile
    from pathlib import Path
    xml = ('<?xml version="1.0"?><mavlink><messages><message id="397" '
           'name="COMPONENT_METADATA"><description>d</description>'
           '<field type="uint32_t" name="time_boot_ms">t</field>'
           '<field type="uint32_t" name="file_crc">c</field>'
           '<field type="char[100]" name="uri">u</field></message></messages></mavlink>')
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "cm.xml").write_text(xml)
        (msg,) = mavparse.MAVXML(str(Path(d) / "cm.xml"), "2.0").message
    assert (msg.id, msg.crc_extra) == (MSG_ID_COMPONENT_METADATA, COMPONENT_METADATA_CRC_EXTRA)
    assert getattr(mavlink, "MAVLINK_MSG_ID_COMPONENT_METADATA", 397) == 397
    CM.register()
    mav = mavlink.MAVLink(None, 1, 1)
    frame = CM.MAVLink_component_metadata_message(1234, 0xDEADBEEF, "mftp://a/b").pack(mav)
    back = mavlink.MAVLink(None, 255, 190).decode(bytearray(frame))
    assert (back.get_type(), back.time_boot_ms, back.file_crc, back.uri) == \
        ("COMPONENT_METADATA", 1234, 0xDEADBEEF, "mftp://a/b")
    assert CM.parse_mftp("mftp://[;comp=1]/log/x.ulg") == (1, "/log/x.ulg")
    assert CM.parse_mftp("https://example.com/p.json") is None
