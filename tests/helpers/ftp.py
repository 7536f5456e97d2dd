"""Unit-test stand-ins for driving the plant's FTP server directly: a received message and a
link that collects what the server sends, and one request/answers exchange."""
from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sitl_plant.firmware import ftp as F


class _Msg:
    def __init__(self, payload: bytes, target_system: int = 1):
        self.payload = payload
        self.target_system = target_system

    def get_srcSystem(self):
        return 255

    def get_srcComponent(self):
        return 190


class _Link:
    """Collects the FTP payloads the server sends (a unit test's stand-in for a Link)."""

    def __init__(self):
        self.mav = mavlink.MAVLink(None, 1, 1)
        self.sent = []

    def send(self, msg):
        self.sent.append(bytes(msg.payload))


def _req(server, link, opcode, data=b"", offset=0, session=0, size=None, seq=7):
    link.sent.clear()
    payload = F.HEADER.pack(seq, session, opcode, len(data) if size is None else size, 0, 0,
                            0, offset) + data
    server.handle(_Msg(payload.ljust(F.PAYLOAD_LEN, b"\0")), link)
    while server.busy:
        server.pump()
    out = []
    for p in link.sent:
        seq_, sess, op, size_, req, bc, _pad, ofs = F.HEADER.unpack_from(p)
        out.append((op, req, p[12:12 + size_], ofs, bc, seq_))
    return out
