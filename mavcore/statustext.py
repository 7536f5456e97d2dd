"""STATUSTEXT longer than its 50-character field: MAVLink 2's chunks, split and joined.

MAVLink common.xml, STATUSTEXT (253): ``text`` holds 50 characters, NUL-terminated when shorter;
``id`` 0 means the message is its only chunk; a non-zero ``id`` groups the chunks of one text,
numbered by ``chunk_seq`` from 0, and a NUL in ``text`` marks the last one. PX4 sends a longer
text as consecutive 50-character chunks of one id (src/modules/mavlink/streams/STATUSTEXT.hpp),
and QGroundControl joins them again per component and id, a chunk shorter than 50 characters
completing the text (src/Utilities/StatusTextHandler.cc ``_handleStatusText``; formerly
src/Vehicle/Vehicle.cc). The plant sends them so (sitl_plant/simulator.py ``notify``) and the GCS
joins them (gcs_cli/connection.py).

Pure: no pymavlink, no I/O (the GCS imports it on every command).
"""
from __future__ import annotations

TEXT_LEN = 50          # STATUSTEXT.text
MAX_CHUNKS = 256       # chunk_seq is a uint8


def split(text: str, text_id: int) -> list[tuple[bytes, int, int]]:
    """(text, id, chunk_seq) of each STATUSTEXT that carries ``text``.

    A text that fits is one message with id 0. A longer one is 50-byte chunks with ``text_id``
    (1..65535, the sender's counter) and chunk_seq 0, 1, ...; the last is shorter than 50 bytes,
    so it is NUL-terminated on the wire and a receiver knows the text is complete. A text whose
    length is a multiple of 50 gets a trailing space for that: PX4 sends its last chunk full,
    and QGroundControl then completes the text only on a timeout, with " ... " for the chunk
    it waited for (an empty chunk would show the same). At most MAX_CHUNKS chunks; a longer
    text is cut."""
    data = text.encode("utf-8", "replace")
    if len(data) <= TEXT_LEN:
        return [(data, 0, 0)]
    if not 0 < text_id <= 0xFFFF:
        raise ValueError(f"STATUSTEXT id {text_id} must be in 1..65535 for a chunked text")
    data = data[:TEXT_LEN * MAX_CHUNKS - 1]
    if len(data) % TEXT_LEN == 0:
        data += b" "
    return [(data[i:i + TEXT_LEN], text_id, seq)
            for seq, i in enumerate(range(0, len(data), TEXT_LEN))]


class Joiner:
    """Joins chunked STATUSTEXTs again, per sender (sysid, compid) and id.

    ``add`` returns the text of the message a STATUSTEXT belongs to as far as it has arrived and
    whether it is complete: id 0 is complete at once; chunks are ordered by chunk_seq, and the
    text is complete when a chunk shorter than 50 characters (NUL-terminated) has arrived and
    none before it is missing. A new id from a sender drops that sender's unfinished text (a
    lost last chunk must not glue two messages together); a chunk of the text a sender
    completed last (a duplicate) gives that text again."""

    def __init__(self) -> None:
        self._open: dict[tuple[int, int], tuple[int, dict[int, str], int | None]] = {}
        self._done: dict[tuple[int, int], tuple[int, str]] = {}

    def add(self, sender: tuple[int, int], text: str, text_id: int,
            chunk_seq: int) -> tuple[str, bool]:
        if not text_id:
            self._open.pop(sender, None)
            return text, True
        done_id, done_text = self._done.get(sender, (0, ""))
        if text_id == done_id:
            return done_text, True
        current = self._open.get(sender)
        if current is None or current[0] != text_id:
            current = (text_id, {}, None)
        tid, parts, last = current
        parts[chunk_seq] = text
        if len(text.encode("utf-8", "replace")) < TEXT_LEN:
            last = chunk_seq
        joined = "".join(parts[k] for k in sorted(parts))
        done = last is not None and all(k in parts for k in range(last + 1))
        if done:
            self._open.pop(sender, None)
            joined = "".join(parts[k] for k in range(last + 1))
            self._done[sender] = (tid, joined)
        else:
            self._open[sender] = (tid, parts, last)
        return joined, done

    def add_message(self, msg) -> tuple[str, bool]:
        """``add`` for a pymavlink STATUSTEXT message (MAVLink 1 frames carry no id: 0)."""
        text, done = self.add((msg.get_srcSystem(), msg.get_srcComponent()), msg.text,
                              getattr(msg, "id", 0) or 0, getattr(msg, "chunk_seq", 0) or 0)
        return text.rstrip(" "), done
