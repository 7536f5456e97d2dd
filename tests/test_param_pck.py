"""``@PARAM/param.pck`` as PX4 main serves it (sitl_plant/firmware/param_pck.py), decoded by
MAVProxy's own parser (MAVProxy/modules/lib/param_ftp.py), and its open on the FTP server with
and without the plant's --param-pck (unit)."""
from __future__ import annotations

import errno
import random
import struct

import pytest
from MAVProxy.modules.lib.param_ftp import ftp_param_decode

from mavcore.model.airframe import load_airframe
from sitl_plant.closed_loop import plant_params
from sitl_plant.firmware import ftp as F
from sitl_plant.firmware.ftp import FtpServer
from sitl_plant.firmware.param_pck import ParamPckFile, parse_query
from helpers.ftp import _Link, _req

# non-default values: INT32 and REAL32, so that withdefaults=1 writes defaults of both types
CHANGED = {"COM_RC_IN_MODE": 2, "NAV_RCL_ACT": 1, "COM_RC_LOSS_T": 3.25, "MPC_XY_VEL_MAX": 7.5}


@pytest.fixture
def params():
    p = plant_params(load_airframe("x500"))
    for name, value in CHANGED.items():
        p.set(name, value)
    return p


def _expected(params, name):
    d = params.defs[name]
    if d.type == "INT32":
        return 3, int(params.values[name]), int(d.default)
    f32 = lambda v: struct.unpack("<f", struct.pack("<f", v))[0]   # noqa: E731
    return 4, f32(params.values[name]), f32(d.default)


def _entries(data: bytes):
    """(pad, common_len, value offset, value and default length) of each entry: the layout,
    walked as MAVProxy's parser walks it."""
    out, pos = [], 6
    while pos < len(data):
        pad = 0
        while pos < len(data) and data[pos] == 0:
            pos, pad = pos + 1, pad + 1
        if pos == len(data):
            break
        flags, plen = data[pos] >> 4, data[pos + 1]
        name_len, common = (plen >> 4) + 1, plen & 0x0F
        vlen = 8 if flags & 1 else 4
        out.append((pad, common, pos + 2 + name_len, vlen))
        pos += 2 + name_len + vlen
    return out


@pytest.mark.parametrize("with_defaults", [0, 1])
def test_mavproxy_decodes_every_parameter(params, with_defaults):
    pck = ParamPckFile(params, f"@PARAM/param.pck?withdefaults={with_defaults}", 239)
    data = pck.read()
    assert len(data) == pck.size
    pdata = ftp_param_decode(data)
    assert pdata is not None
    got = [(n.decode(), t, v) for n, v, t in pdata.params]
    assert [g[0] for g in got] == params.names            # every parameter, in index order
    for name, ptype, value in got:
        t, v, _d = _expected(params, name)
        assert (ptype, value) == (t, v), name
    if with_defaults:
        assert struct.unpack_from("<H", data)[0] == 0x671C
        defaults = {n.decode(): v for n, v, _t in pdata.defaults}
        assert defaults == {n: _expected(params, n)[2] for n in params.names}
        # a default is written only for a value that differs from it (the airframe's gains
        # and the changes above), as PX4 main's memcmp
        flagged = {n for n, (*_x, vlen) in zip(params.names, _entries(data)) if vlen == 8}
        differ = {n for n in params.names if _expected(params, n)[1] != _expected(params, n)[2]}
        assert flagged == differ and set(CHANGED) <= flagged
    else:
        assert pdata.defaults is None and struct.unpack_from("<H", data)[0] == 0x671B
    layout = _entries(data)
    assert any(common > 0 for _p, common, _o, _l in layout)        # names share prefixes
    for _pad, _c, ofs, vlen in layout:                            # no value straddles a block
        assert ofs // 239 == (ofs + vlen - 1) // 239


def test_padding_at_block_edges_small_blocks(params):
    # 16-byte blocks force padding before many entries; MAVProxy skips it as padding
    pck = ParamPckFile(params, "@PARAM/param.pck?withdefaults=1", 16)
    data = pck.read()
    layout = _entries(data)
    assert sum(1 for pad, *_ in layout if pad) > 10
    for _pad, _c, ofs, vlen in layout:
        assert ofs // 16 == (ofs + vlen - 1) // 16
    pdata = ftp_param_decode(data)
    assert [n.decode() for n, _v, _t in pdata.params] == params.names
    assert dict((n.decode(), v) for n, v, _t in pdata.params)["COM_RC_LOSS_T"] == 3.25


def test_start_and_count(params):
    names = params.names
    pck = ParamPckFile(params, "@PARAM/param.pck?start=10&count=25", 239)
    data = pck.read()
    assert struct.unpack_from("<HHH", data) == (0x671B, 25, len(names))
    # MAVProxy's parser wants num_params == total_params (it reads whole files only): the same
    # entries with the header's total set to the file's count
    assert ftp_param_decode(data) is None
    pdata = ftp_param_decode(data[:4] + struct.pack("<H", 25) + data[6:])
    assert [n.decode() for n, _v, _t in pdata.params] == names[10:35]
    # start alone: to the end; a count past the end: to the end; an unknown option: ignored
    last = len(names) - 5
    for query, expect in ((f"start={last}", names[last:]),
                          (f"start={last}&count=100", names[last:]),
                          ("count=3&foo=1", names[:3])):
        data = ParamPckFile(params, "@PARAM/param.pck?" + query, 239).read()
        n = len(expect)
        pdata = ftp_param_decode(data[:4] + struct.pack("<H", n) + data[6:])
        assert [x.decode() for x, _v, _t in pdata.params] == expect, query
    assert parse_query("@PARAM/param.pck?start=-1") == (2**64 - 1, 0, 0)   # strtoul's wrap


def test_values_are_read_live_layout_frozen(params):
    pck = ParamPckFile(params, "@PARAM/param.pck?withdefaults=1", 239)
    size = pck.size
    params.set("COM_RC_LOSS_T", 4.5)
    params.set("MPC_XY_VEL_MAX", params.defs["MPC_XY_VEL_MAX"].default)   # back to default
    pck.seek(0)
    data = pck.read()
    assert len(data) == size
    values = {n.decode(): v for n, v, _t in ftp_param_decode(data).params}
    assert values["COM_RC_LOSS_T"] == 4.5


@pytest.fixture
def server(tmp_path, params):
    return FtpServer(tmp_path / "root", 1, params, param_pck=True), _Link()


def test_ftp_serves_it_with_the_option(server, params):
    srv, link = server
    [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, b"@PARAM/param.pck?withdefaults=1")
    assert op == F.ACK
    size = struct.unpack("<I", data[:4])[0]
    blob = b""
    while len(blob) < size:
        [(op, _r, chunk, ofs, *_)] = _req(srv, link, F.READ, offset=len(blob), size=239)
        assert op == F.ACK and ofs == len(blob)
        blob += chunk
    [(op, _r, data, *_)] = _req(srv, link, F.READ, offset=size, size=239)
    assert (op, data) == (F.NAK, bytes([F.ERR_EOF]))
    assert [n.decode() for n, _v, _t in ftp_param_decode(blob).params] == params.names
    assert _req(srv, link, F.TERMINATE)[0][0] == F.ACK
    # burst read, as MAVProxy reads it
    _req(srv, link, F.OPEN_RO, b"@PARAM/param.pck")
    replies = _req(srv, link, F.BURST, size=239)
    burst = b"".join(d for op, _r, d, *_ in replies if op == F.ACK)
    assert ftp_param_decode(burst) is not None and replies[-1][4] == 1
    _req(srv, link, F.TERMINATE)


def test_ftp_refuses_invalid_queries_as_px4(server, params):
    srv, link = server
    used = len(params.names)
    for query in ("withdefaults=2", "count=65535", f"start={used}", "start=-1"):
        [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, b"@PARAM/param.pck?" + query.encode())
        assert (op, data) == (F.NAK, bytes([F.ERR_FAIL_ERRNO, errno.EINVAL])), query
    # not the path (PX4 compares it as sent): files of the root, none there
    for path in (b"/@PARAM/param.pck", b"@PARAM/param.pckx"):
        [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, path)
        assert (op, data) == (F.NAK, bytes([F.ERR_FILE_NOT_FOUND])), path


def test_random_queries_are_answered_ack_or_einval(server):
    # the query is the client's: any bytes after the path open the file or are refused
    srv, link = server
    rng = random.Random(28435)
    words = [b"start=", b"count=", b"withdefaults=", b"&", b"?", b"-", b"1", b"0", b"99999999999",
             b" ", b"\xff", b"=", b"x"]
    for _ in range(300):
        query = b"".join(rng.choice(words) for _ in range(rng.randrange(8)))
        [(op, _r, data, *_)] = _req(srv, link, F.OPEN_RO, b"@PARAM/param.pck?" + query)
        assert op == F.ACK or data == bytes([F.ERR_FAIL_ERRNO, errno.EINVAL]), query
        if op == F.ACK:
            size = struct.unpack("<I", data[:4])[0]
            [(op, _r, chunk, *_)] = _req(srv, link, F.READ, offset=0, size=239)
            assert op == F.ACK and len(chunk) == min(size, 239)
            assert _req(srv, link, F.TERMINATE)[0][0] == F.ACK
