"""offboard.trial_protocol.TrialProtocol on its own (a stub node): the plant's lockstep
refusal is final and said once; a lockstep accept turns lockstep on."""
from __future__ import annotations

from types import SimpleNamespace

from pymavlink.dialects.v20.common import MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED

from mavcore.wire import CMD_LOCKSTEP
from offboard.trial_protocol import TrialProtocol


class _Node(TrialProtocol):
    def __init__(self):
        self.lockstep_on, self.lockstep_refused, self.said = False, False, []
        self.lockstep_period_us, self._lockstep_asked_us = 0, 4000

    def notify(self, text, severity=6):
        self.said.append(text)


def _ack(result):
    return SimpleNamespace(command=CMD_LOCKSTEP, result=result)


def test_lockstep_refusal_is_final_and_said_once():
    node = _Node()
    node.on_plant_ack(_ack(MAV_RESULT_DENIED))
    node.on_plant_ack(_ack(MAV_RESULT_DENIED))
    assert not node.lockstep_on and node.lockstep_refused
    assert len(node.said) == 1 and "lockstep refused" in node.said[0]


def test_lockstep_accept_turns_it_on():
    node = _Node()
    node.on_plant_ack(_ack(MAV_RESULT_ACCEPTED))
    assert node.lockstep_on and not node.lockstep_refused and not node.said
    assert node.lockstep_period_us == 4000   # the period asked for is now the plant's
