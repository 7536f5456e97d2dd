"""The standard modes protocol as PX4 speaks it (mavcore/standard_modes.py): AVAILABLE_MODES on
MAV_CMD_REQUEST_MESSAGE, CURRENT_MODE streamed and on each mode change. pymavlink 2.4.50 lacks
the messages, so the plant's frames are checked against a real pymavlink decoder generated
(pymavlink's mavgen) from the three messages' definitions in MAVLink common.xml, copied below,
and through the project's classes on a live link."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from helpers.link import HOLD, command
from mavcore import standard_modes, wire
from mavcore.px4_mode import Mode

# MAVLink common.xml (mavlink/mavlink, message_definitions/v1.0/common.xml), the three messages
# as defined there (descriptions and enum attributes left out: they do not reach the wire)
DEFINITIONS = """<?xml version="1.0"?>
<mavlink><version>3</version><dialect>0</dialect><messages>
<message id="435" name="AVAILABLE_MODES"><description>.</description>
  <field type="uint8_t" name="number_modes">.</field>
  <field type="uint8_t" name="mode_index">.</field>
  <field type="uint8_t" name="standard_mode">.</field>
  <field type="uint32_t" name="custom_mode">.</field>
  <field type="uint32_t" name="properties">.</field>
  <field type="char[35]" name="mode_name">.</field>
</message>
<message id="436" name="CURRENT_MODE"><description>.</description>
  <field type="uint8_t" name="standard_mode">.</field>
  <field type="uint32_t" name="custom_mode">.</field>
  <field type="uint32_t" name="intended_custom_mode" invalid="0">.</field>
</message>
<message id="437" name="AVAILABLE_MODES_MONITOR"><description>.</description>
  <field type="uint8_t" name="seq">.</field>
</message>
</messages></mavlink>
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """pymavlink's own decoder for the definitions (mavgen, Python, MAVLink 2)."""
    from pymavlink.generator import mavgen
    d = tmp_path_factory.mktemp("standard_modes")
    xml = d / "standard_modes.xml"
    xml.write_text(DEFINITIONS)
    out = d / "standard_modes_dialect.py"
    opts = mavgen.Opts(str(out), wire_protocol="2.0", language="Python3", validate=False)
    assert mavgen.mavgen(opts, [str(xml)])
    spec = importlib.util.spec_from_file_location("standard_modes_dialect", out)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _decode(reference, msgbuf: bytes):
    return reference.MAVLink(None).decode(bytearray(msgbuf))


def test_the_ids_and_crc_extras_are_mavlinks(reference):
    for cls in standard_modes.CLASSES:
        ref = reference.mavlink_map[cls.id]
        assert (ref.msgname, ref.crc_extra) == (cls.msgname, cls.crc_extra)
        assert ref.unpacker.size == cls.unpacker.size


def test_a_generated_decoder_reads_the_plants_messages(reference):
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    modes = standard_modes.available_modes(0)
    got = _decode(reference, modes[2].pack(mav))        # Position
    assert (got.number_modes, got.mode_index, got.standard_mode, got.custom_mode,
            got.properties) == (15, 3, wire.MAV_STANDARD_MODE_POSITION_HOLD,
                                Mode.POSCTL.custom_mode, 0)
    got = _decode(reference, modes[4].pack(mav))        # Hold: non-standard, named, advanced
    assert (got.standard_mode, got.custom_mode, got.properties) == (
        wire.MAV_STANDARD_MODE_NON_STANDARD, HOLD, wire.MAV_MODE_PROPERTY_ADVANCED)
    assert got.mode_name in ("Hold", b"Hold")
    got = _decode(reference, standard_modes.current_mode(Mode.AUTO_LOITER, Mode.POSCTL)
                  .pack(mav))
    assert (got.standard_mode, got.custom_mode, got.intended_custom_mode) == (
        wire.MAV_STANDARD_MODE_NON_STANDARD, HOLD, Mode.POSCTL.custom_mode)
    got = _decode(reference, standard_modes.MAVLink_available_modes_monitor_message(7)
                  .pack(mav))
    assert got.seq == 7


def test_available_modes_on_request_and_current_mode_streamed(sitl_plant, mavlink_peer):
    standard_modes.register()
    gcs = mavlink_peer(sitl_plant.gcs_url)
    cur = gcs.wait("CURRENT_MODE", 5.0)
    assert cur is not None and (cur.custom_mode, cur.intended_custom_mode) == (HOLD, HOLD)
    gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                              wire.MSG_ID_AVAILABLE_MODES, 0, 0, 0, 0, 0, 0)
    got = gcs.collect(2.0)
    acks = [m for m in got if m.get_type() == "COMMAND_ACK"]
    assert [a.result for a in acks] == [mavlink.MAV_RESULT_ACCEPTED]
    modes = {m.mode_index: m for m in got if m.get_type() == "AVAILABLE_MODES"}
    assert sorted(modes) == list(range(1, 16)) and {m.number_modes for m in modes.values()} == {15}
    by_mode = {Mode.from_custom_mode(m.custom_mode): m for m in modes.values()}
    assert set(by_mode) == {mode for mode, _n, _s in standard_modes.MODES}
    assert by_mode[Mode.ORBIT].standard_mode == wire.MAV_STANDARD_MODE_ORBIT
    assert by_mode[Mode.AUTO_RTL].standard_mode == wire.MAV_STANDARD_MODE_SAFE_RECOVERY
    assert by_mode[Mode.AUTO_FOLLOW_TARGET].mode_name == "Follow Target"
    assert by_mode[Mode.AUTO_PRECLAND].properties & wire.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
    one = command(gcs, mavlink.MAV_CMD_REQUEST_MESSAGE, wire.MSG_ID_AVAILABLE_MODES, 9)
    assert one is not None and one.result == mavlink.MAV_RESULT_ACCEPTED
    past = command(gcs, mavlink.MAV_CMD_REQUEST_MESSAGE, wire.MSG_ID_AVAILABLE_MODES, 16)
    assert past is not None and past.result == mavlink.MAV_RESULT_FAILED
    # a mode change is announced at once
    ack = command(gcs, mavlink.MAV_CMD_DO_SET_MODE, 1, 3, 0)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    cur = gcs.wait("CURRENT_MODE", 3.0, lambda m: m.custom_mode == Mode.POSCTL.custom_mode)
    assert cur is not None and cur.standard_mode == wire.MAV_STANDARD_MODE_POSITION_HOLD
    assert gcs.wait("AVAILABLE_MODES_MONITOR", 3.5) is None   # the set of modes never changes
