"""Unit: STATUSTEXT chunks (mavcore/statustext.py), as MAVLink's common.xml defines them and
PX4 sends them (src/modules/mavlink/streams/STATUSTEXT.hpp): a text that fits is one message with
id 0; a longer one is 50-character chunks of one id, chunk_seq 0, 1, ..., the last shorter than
50 (NUL-terminated); ground stations join them per sender and id."""
from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavcore.statustext import MAX_CHUNKS, TEXT_LEN, Joiner, split

REFUSAL = "Switching to OFFBOARD is currently not possible: no offboard signal"


def _wire(text: str, text_id: int = 7, sysid: int = 1, compid: int = 1) -> list:
    """The STATUSTEXTs a plant sends for text, decoded by pymavlink as a GCS decodes them."""
    out = []
    sender = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    for data, tid, seq in split(text, text_id):
        frame = sender.statustext_encode(4, data, tid, seq).pack(sender)
        out.append(mavlink.MAVLink(None).parse_char(bytearray(frame)))
    return out


@pytest.mark.parametrize("text", ["", "Armed by external command", "x" * TEXT_LEN])
def test_a_text_that_fits_is_one_message_with_id_zero(text):
    assert split(text, 9) == [(text.encode(), 0, 0)]


def test_a_long_refusal_is_two_chunks_of_one_id():
    msgs = _wire(REFUSAL, 42)
    assert [(m.id, m.chunk_seq) for m in msgs] == [(42, 0), (42, 1)]
    assert len(msgs[0].text) == TEXT_LEN and len(msgs[1].text) < TEXT_LEN
    assert "".join(m.text for m in msgs) == REFUSAL


def test_a_multiple_of_50_ends_in_a_short_chunk():
    text = "y" * (2 * TEXT_LEN)
    chunks = split(text, 3)
    assert [len(d) for d, _, _ in chunks] == [TEXT_LEN, TEXT_LEN, 1]   # a trailing space
    j = Joiner()
    assert [j.add_message(m) for m in _wire(text)][-1] == (text, True)


def test_chunked_text_needs_an_id_and_is_capped():
    with pytest.raises(ValueError):
        split(REFUSAL, 0)
    assert len(split("z" * (TEXT_LEN * MAX_CHUNKS + 10), 1)) == MAX_CHUNKS


def test_joiner_joins_in_order_of_chunk_seq_and_says_when_whole():
    j = Joiner()
    first, second = _wire(REFUSAL)
    assert j.add_message(second) == (second.text, False)      # the last chunk came first
    assert j.add_message(first) == (REFUSAL, True)
    assert j.add_message(second) == (REFUSAL, True), "a duplicate gives the text again"


def test_joiner_keeps_senders_apart_and_drops_an_unfinished_text_on_a_new_id():
    j = Joiner()
    plant = _wire(REFUSAL, 5)
    offboard = _wire("offboard: " + "w" * 60, 5, compid=191)
    assert j.add_message(plant[0]) == (plant[0].text, False)
    assert j.add_message(offboard[0])[1] is False
    assert j.add_message(offboard[1]) == ("offboard: " + "w" * 60, True)
    assert j.add_message(plant[1]) == (REFUSAL, True)
    lost = _wire(REFUSAL, 6)[0]                 # its second chunk never comes
    assert j.add_message(lost)[1] is False
    nxt = _wire("Disarmed by auto disarm on land", 0)[0]
    assert j.add_message(nxt) == ("Disarmed by auto disarm on land", True)
