"""gcs_cli.param.set_ on its own (a scripted vehicle, no link): a copy of the read's PARAM_VALUE
(a datagram duplicated or delayed on a lossy link) does not confirm a set; only an answer the
component sent after it does, so a lost PARAM_SET is sent again; a value already there to the
wire's float32 is not sent at all (docs/reliability.md)."""
from __future__ import annotations

import math
import struct
from types import SimpleNamespace

from gcs_cli import param

NAME, COMPID = "LEM_RATE", 191
DEFAULT = 2 * math.pi / 10                                # the component's double default
ON_WIRE = struct.unpack("<f", struct.pack("<f", DEFAULT))[0]


class _Msg:
    def __init__(self, seq: int, value: float = ON_WIRE):
        self.seq, self.param_value, self.param_type = seq, value, param.REAL32
        self.param_id = NAME

    def get_type(self):
        return "PARAM_VALUE"

    def get_srcSystem(self):
        return 1

    def get_srcComponent(self):
        return COMPID

    def get_seq(self):
        return self.seq


class _Vehicle:
    """Answers the read with frame seq 7; then plays `after_set[i]` (messages, None = silence)
    after the i-th PARAM_SET."""

    def __init__(self, after_set):
        self.sysid, self.sets, self.queue, self.after_set = 1, 0, [], after_set
        mav = SimpleNamespace(param_request_read_send=lambda *a: self.queue.append(_Msg(7)),
                              param_set_send=self._set)
        self.conn = SimpleNamespace(mav=mav)

    def _set(self, *args):
        self.queue.extend(self.after_set[self.sets])
        self.sets += 1

    def recv(self, types, timeout_s=1.0, predicate=None):
        while self.queue:
            m = self.queue.pop(0)
            if m is not None and (predicate is None or predicate(m)):
                return m
            if m is None:
                return None
        return None


NEW = 0.5                                                  # exact in float32


def test_a_copy_of_the_read_does_not_confirm_a_lost_set():
    # the first PARAM_SET is lost and the read's answer arrives again (relay duplicate); the
    # second PARAM_SET is answered
    vehicle = _Vehicle([[_Msg(7), None], [_Msg(8, NEW)]])
    assert param.set_(vehicle, NAME, NEW, COMPID) == NEW
    assert vehicle.sets == 2


def test_the_sets_own_answer_confirms_it_at_once():
    vehicle = _Vehicle([[_Msg(8, NEW)]])
    assert param.set_(vehicle, NAME, NEW, COMPID) == NEW
    assert vehicle.sets == 1


def test_a_value_already_there_on_the_wire_is_not_sent():
    """The component keeps its double default (2 pi / 10): asked for the same number, nothing
    is sent, so it keeps it on a clean link and on a lossy one alike (a set sent, lost and then
    confirmed by a second answer to the read would leave it; one that arrived would store the
    float32)."""
    vehicle = _Vehicle([])
    assert param.set_(vehicle, NAME, DEFAULT, COMPID) == ON_WIRE
    assert vehicle.sets == 0
    assert param.set_(vehicle, NAME, ON_WIRE, COMPID) == ON_WIRE and vehicle.sets == 0
