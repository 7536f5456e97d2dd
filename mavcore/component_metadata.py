"""MAVLink's component metadata protocol (mavlink.io "Component Metadata Protocol"), as PX4
serves it and QGroundControl reads it: MAV_CMD_REQUEST_MESSAGE of COMPONENT_METADATA to the
autopilot, whose ``uri`` names the *general metadata* file (``mftp://`` = on the vehicle, read
over MAVLink FTP), a JSON document listing each metadata type the component has, with its own
URI and CRC: the parameter metadata among them.

pymavlink 2.4.50's common dialect lacks COMPONENT_METADATA, so the message class is declared
here in pymavlink's own shape (its generated classes), with the numbers of mavcore/wire.py;
``register()`` adds it to the decoding table of every loaded dialect, so that any pymavlink
connection in the process (a test acting as QGroundControl) decodes it as its own messages.

Sources: PX4 ``src/modules/mavlink/streams/COMPONENT_METADATA.hpp`` (sent on request only,
``uri`` ``mftp://etc/extras/component_general.json.xz``), QGroundControl
``src/Vehicle/ComponentInformation/ComponentInformationManager.cc`` and ``CompInfoGeneral.cc``
(the general file: ``version`` 1, ``metadataTypes`` of ``type``, ``uri``, ``fileCrc``; a type
without ``fileCrc`` is ignored), ``src/Vehicle/FTPManager.cc`` (``mftp://[;comp=N]path``).
"""
from __future__ import annotations

import json
import lzma
import re
import struct
import zlib

from pymavlink.dialects.v20 import common as mavlink

from mavcore.wire import (COMP_METADATA_TYPE_PARAMETER, COMPONENT_METADATA_CRC_EXTRA,
                          MSG_ID_COMPONENT_METADATA)

URI_LEN = 100
MFTP = "mftp://"
_MFTP_URI = re.compile(r"^mftp://(?:\[;comp=(\d+)\])?(.*)$")


class MAVLink_component_metadata_message(mavlink.MAVLink_message):
    """COMPONENT_METADATA: time_boot_ms (ms), file_crc (CRC32 of the general metadata file),
    uri (of that file, NUL-terminated in 100 characters)."""

    id = MSG_ID_COMPONENT_METADATA
    msgname = "COMPONENT_METADATA"
    fieldnames = ["time_boot_ms", "file_crc", "uri"]
    ordered_fieldnames = ["time_boot_ms", "file_crc", "uri"]
    fieldtypes = ["uint32_t", "uint32_t", "char"]
    fielddisplays_by_name: dict = {}
    fieldenums_by_name: dict = {}
    fieldunits_by_name = {"time_boot_ms": "ms"}
    native_format = bytearray(b"<IIc")
    orders = [0, 1, 2]
    lengths = [1, 1, 1]
    array_lengths = [0, 0, URI_LEN]
    crc_extra = COMPONENT_METADATA_CRC_EXTRA
    unpacker = struct.Struct(f"<II{URI_LEN}s")
    instance_field = None
    instance_offset = -1

    def __init__(self, time_boot_ms: int, file_crc: int, uri: "bytes | str"):
        mavlink.MAVLink_message.__init__(self, self.id, self.msgname)
        self._fieldnames = self.fieldnames
        self._instance_field = self.instance_field
        self._instance_offset = self.instance_offset
        self.time_boot_ms = time_boot_ms
        self.file_crc = file_crc
        raw = uri.encode() if isinstance(uri, str) else bytes(uri)
        self._uri_raw = raw
        self.uri = raw.split(b"\0", 1)[0].decode("ascii", errors="replace")

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(mav, self.crc_extra,
                          self.unpacker.pack(self.time_boot_ms, self.file_crc, self._uri_raw),
                          force_mavlink1=force_mavlink1)


def register() -> None:
    """Let pymavlink decode COMPONENT_METADATA (idempotent): in the common dialect and in every
    MAVLink 2 dialect loaded (mavutil's default is ardupilotmega, which has its own table)."""
    import sys
    for name, module in list(sys.modules.items()):
        if name.startswith("pymavlink.dialects.v20.") and hasattr(module, "mavlink_map"):
            module.mavlink_map.setdefault(MSG_ID_COMPONENT_METADATA,
                                          MAVLink_component_metadata_message)


def file_crc(data: bytes) -> int:
    """The CRC32 a metadata file is announced with (the standard CRC-32, zlib's)."""
    return zlib.crc32(data) & 0xFFFFFFFF


def general_metadata(types: dict[int, tuple[str, bytes]]) -> bytes:
    """The general metadata file (``component_general.json.xz``): for each COMP_METADATA_TYPE,
    (its uri, the bytes served there), listed with their CRC; xz-compressed as PX4's."""
    doc = {"version": 1, "metadataTypes": [
        {"type": t, "uri": uri, "fileCrc": file_crc(data)} for t, (uri, data) in sorted(
            types.items())]}
    return lzma.compress(json.dumps(doc).encode(), format=lzma.FORMAT_XZ)


def parse_mftp(uri: str) -> tuple[int | None, str] | None:
    """(component id or None, path) of an ``mftp://[;comp=N]path`` URI, as QGroundControl's
    FTPManager reads it; None for another scheme."""
    m = _MFTP_URI.match(uri)
    if m is None:
        return None
    return (int(m.group(1)) if m.group(1) else None), m.group(2)


__all__ = ["MAVLink_component_metadata_message", "register", "file_crc", "general_metadata",
           "parse_mftp", "COMP_METADATA_TYPE_PARAMETER", "MFTP"]
