"""MAVLink FTP on the vehicle's root: PX4's answers (mavlink_ftp.cpp) and path safety, on the
server directly (unit), and random or malformed FTP payloads against a running plant, which
must keep answering and never touch a file outside its root."""
from __future__ import annotations

import os
import random
import struct
import time

import pytest

from sitl_plant.firmware import ftp as F
from sitl_plant.firmware.ftp import FtpServer, px4_crc32
from helpers.ftp import _Link, _req
from sitl_plant.closed_loop import plant_params
from mavcore.model.airframe import load_airframe


@pytest.fixture
def server(tmp_path):
    root = tmp_path / "root"
    (root / "log" / "2024-01-01").mkdir(parents=True)
    (root / "log" / "2024-01-01" / "10_00_00.ulg").write_bytes(bytes(range(256)) * 10)
    (tmp_path / "secret.txt").write_text("outside")
    return FtpServer(root, 1, plant_params(load_airframe("x500"))), _Link(), tmp_path


def test_list_open_read_burst_crc_as_px4(server):
    srv, link, _ = server
    [(op, req, data, _o, _b, seq)] = _req(srv, link, F.LIST, b"/log")
    assert (op, req, data, seq) == (F.ACK, F.LIST, b"D2024-01-01\0", 8)
    [(op, _r, data, *_)] = _req(srv, link, F.LIST, b"/fs/microsd/log/2024-01-01")
    assert data == b"F10_00_00.ulg\t2560\0"
    [(op, _r, data, *_)] = _req(srv, link, F.LIST, b"/log", offset=1)
    assert (op, data) == (F.NAK, bytes([F.ERR_EOF]))
    [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, b"/log/2024-01-01/10_00_00.ulg")
    assert (op, struct.unpack("<I", data)[0]) == (F.ACK, 2560)
    [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, b"/log/2024-01-01/10_00_00.ulg")
    assert (op, data) == (F.NAK, bytes([F.ERR_NO_SESSIONS]))
    [(op, _r, data, ofs, *_)] = _req(srv, link, F.READ, offset=239, size=239)
    assert (op, data, ofs) == (F.ACK, (bytes(range(256)) * 10)[239:478], 239)
    burst = _req(srv, link, F.BURST, offset=0, size=239)
    assert b"".join(d for *_x, d, _o, _b, _s in [(b[0], b[1], b[2], b[3], b[4], b[5])
                                                 for b in burst]) == bytes(range(256)) * 10
    assert burst[-1][4] == 1 and all(b[4] == 0 for b in burst[:-1])
    assert [b[5] for b in burst] == list(range(8, 8 + len(burst)))
    [(op, _r, data, *_)] = _req(srv, link, F.READ, offset=2560, size=239)
    assert (op, data) == (F.NAK, bytes([F.ERR_EOF]))
    assert _req(srv, link, F.TERMINATE)[0][0] == F.ACK
    [(op, _r, data, *_)] = _req(srv, link, F.READ, offset=0, size=10)
    assert (op, data) == (F.NAK, bytes([F.ERR_INVALID_SESSION]))
    [(op, _r, data, *_)] = _req(srv, link, F.CRC32, b"/log/2024-01-01/10_00_00.ulg")
    assert struct.unpack("<I", data)[0] == px4_crc32(bytes(range(256)) * 10)
    [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, b"/no/such/file")
    assert (op, data) == (F.NAK, bytes([F.ERR_FILE_NOT_FOUND]))
    [(op, _r, data, *_)] = _req(srv, link, 99)
    assert (op, data) == (F.NAK, bytes([F.ERR_UNKNOWN_COMMAND]))
    [(op, _r, data, *_)] = _req(srv, link, F.LIST, b"", size=240)
    assert (op, data) == (F.NAK, bytes([F.ERR_INVALID_DATA_SIZE]))


def test_px4_crc32_is_crc32part():
    # NuttX crc32part with initial 0 and no final xor; zlib's CRC-32 of "123456789" is
    # 0xcbf43926 with both inversions, so without them it is its own value over ~0 start
    assert px4_crc32(b"") == 0
    assert px4_crc32(b"123456789") == px4_crc32(b"56789", px4_crc32(b"1234"))


def test_write_create_remove_inside_the_root(server):
    srv, link, tmp = server
    assert _req(srv, link, F.CREATE, b"/new.txt")[0][0] == F.ACK
    assert _req(srv, link, F.WRITE, b"hello", offset=0)[0][0] == F.ACK
    assert _req(srv, link, F.TERMINATE)[0][0] == F.ACK
    assert (tmp / "root" / "new.txt").read_bytes() == b"hello"
    [(op, _r, data, *_)] = _req(srv, link, F.CREATE, b"/new.txt")
    assert (op, data) == (F.NAK, bytes([F.ERR_FILE_EXISTS]))
    assert _req(srv, link, F.REMOVE, b"/new.txt")[0][0] == F.ACK
    assert not (tmp / "root" / "new.txt").exists()


@pytest.mark.parametrize("path", [b"../secret.txt", b"/log/../../secret.txt",
                                  b"/fs/microsd/../secret.txt", b"log/2024-01-01/../../../secret.txt"])
def test_dot_dot_cannot_leave_the_root(server, path):
    srv, link, tmp = server
    for opcode in (F.OPEN_RO, F.LIST, F.REMOVE, F.CRC32, F.CREATE):
        [(op, _r, data, *_)] = _req(srv, link, opcode, path)
        assert (op, data) == (F.NAK, bytes([F.ERR_FILE_PROTECTED])), (opcode, path)
    assert (tmp / "secret.txt").read_text() == "outside"


def test_absolute_paths_are_inside_the_root(server):
    srv, link, tmp = server
    absolute = str(tmp / "secret.txt").encode()
    [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, absolute)   # root + that path: absent
    assert (op, data) == (F.NAK, bytes([F.ERR_FILE_NOT_FOUND]))
    [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, b"/etc/passwd")
    assert (op, data) == (F.NAK, bytes([F.ERR_FILE_NOT_FOUND]))


def test_symlinks_out_of_the_root_are_refused_and_not_listed(server):
    srv, link, tmp = server
    os.symlink(tmp / "secret.txt", tmp / "root" / "link.txt")
    os.symlink(tmp, tmp / "root" / "outdir")
    for path in (b"/link.txt", b"/outdir/secret.txt"):
        [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, path)
        assert (op, data) == (F.NAK, bytes([F.ERR_FILE_PROTECTED])), path
    [(op, _r, data, *_)] = _req(srv, link, F.LIST, b"/")
    assert b"link" not in data and b"outdir" not in data and b"Dlog\0" in data
    [(op, _r, data, *_)] = _req(srv, link, F.REMOVE, b"/outdir/secret.txt")
    assert op == F.NAK and (tmp / "secret.txt").exists()


def test_no_ardupilot_param_pck_as_px4(server):
    # PX4 v1.16's mavlink_ftp.cpp has no @PARAM/param.pck (ArduPilot's AP_Filesystem_Param.cpp):
    # the open finds no file, and MAVProxy falls back to PARAM_REQUEST_LIST (docs/logs.md says
    # why serving one would break MAVProxy's `param set` of INT32 parameters). The plant's
    # --param-pck serves it as PX4 main does (tests/test_param_pck.py).
    srv, link, _ = server
    for path in (b"@PARAM/param.pck", b"@PARAM/param.pck?withdefaults=1"):
        [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, path)
        assert (op, data) == (F.NAK, bytes([F.ERR_FILE_NOT_FOUND])), path


def test_ftp_fuzz_never_stops_the_plant_or_leaves_its_root(sitl_plant, mavlink_peer, tmp_path):
    peer = mavlink_peer(sitl_plant.gcs_url)
    rng = random.Random(12)
    outside = set(os.listdir(tmp_path))
    names = [b"../x", b"/../../etc/passwd", b"/log", b"@PARAM/param.pck", b"\xff\xfe",
             b"/" * 200, b"a\0b", b"", b"/log/../..", b"./././"]
    for i in range(400):
        if i % 2:
            payload = bytes(rng.getrandbits(8) for _ in range(rng.randrange(0, 252)))
        else:
            name = rng.choice(names)
            payload = F.HEADER.pack(rng.randrange(65536), rng.randrange(3), rng.randrange(20),
                                    rng.choice((len(name), 255, 0)), 0, 0, 0,
                                    rng.choice((0, 1, 2**32 - 1))) + name
        peer.mav.file_transfer_protocol_send(0, 1, 1, payload[:251].ljust(251, b"\0"))
        if i % 50 == 0:
            time.sleep(0.01)
    # still alive and answering FTP as before (asked up to three times: the fuzz's own
    # answers may still be in flight)
    reply = None
    for seq in (1000, 2000, 3000):
        peer.mav.file_transfer_protocol_send(
            0, 1, 1, (F.HEADER.pack(seq, 0, F.RESET, 0, 0, 0, 0, 0)).ljust(251, b"\0"))
        peer.mav.file_transfer_protocol_send(0, 1, 1, (F.HEADER.pack(
            seq + 1, 0, F.LIST, 4, 0, 0, 0, 0) + b"/log").ljust(251, b"\0"))
        reply = peer.wait("FILE_TRANSFER_PROTOCOL", 3.0,
                          lambda m, s=seq: F.HEADER.unpack_from(bytes(m.payload))[0] == s + 2)
        if reply is not None:
            break
    assert reply is not None and F.HEADER.unpack_from(bytes(reply.payload))[2] == F.ACK
    assert peer.wait("HEARTBEAT", 3.0) is not None
    assert sitl_plant.process.poll() is None
    new_outside = set(os.listdir(tmp_path)) - outside
    assert not new_outside, new_outside
