"""offboard.trial_protocol.TrialProtocol on its own (a stub node): the plant's lockstep
refusal is final and said once; a lockstep accept turns lockstep on; in lockstep a trial reset
counts only when the plant did every part in the period it was asked in and its acks came before
the next state (otherwise it is asked again), in real time (or after a stall ended lockstep, or
after many attempts) at its acks."""
from __future__ import annotations

from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20.common import (MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED,
                                           MAV_RESULT_TEMPORARILY_REJECTED)

from mavcore.wire import CMD_LOCKSTEP, CMD_RESET, CMD_RESET_ACC
from offboard.trial import Phase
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


class _Runner:
    def __init__(self):
        self.phase, self.done = Phase.RESET, 0

    def reset_done(self, t_s):
        self.done += 1


def _resetting(lockstep: bool, asked_ms: int = 5000, last_ms: int = 5000) -> _Node:
    """A node in RESET that asked for 31010 + 31013 in the state of asked_ms, its newest state
    last_ms."""
    node = _Node()
    node.lockstep_on, node.runner, node.est = lockstep, _Runner(), None
    node._reset_acks, node._reset_ms = {CMD_RESET, CMD_RESET_ACC}, set()
    node._reset_tick_ms, node.last_stamp_us = asked_ms, last_ms * 1000
    node._reset_done_ms, node._reset_again = None, False
    node.lockstep_period_us, node._last_dt_us, node._reset_tries = 10000, 10000, 0
    return node


def _reset_ack(command, done_ms, result=MAV_RESULT_ACCEPTED):
    return SimpleNamespace(command=command, result=result, result_param2=done_ms)


def test_a_lockstep_reset_done_in_its_period_and_acked_in_time_starts_the_trial_next():
    node = _resetting(lockstep=True)
    node.on_plant_ack(_reset_ack(CMD_RESET_ACC, 5000))   # in either order
    assert node._reset_done_ms is None
    node.on_plant_ack(_reset_ack(CMD_RESET, 5000))
    assert node._reset_done_ms == 5000 and not node._reset_again
    assert node.runner.done == 0   # RUN from the next state (node.tick), not at the ack


@pytest.mark.parametrize("why, done_ms, last_ms", [
    ("an ack came after the next state", (5000, 5000), 5010),
    ("the plant did it a period late (its request came after the setpoint)", (5010, 5010), 5010),
    ("the two parts in different periods", (5000, 5010), 5010),
])
def test_a_lockstep_reset_moved_by_the_link_is_asked_again(why, done_ms, last_ms):
    node = _resetting(lockstep=True, last_ms=last_ms)
    node.on_plant_ack(_reset_ack(CMD_RESET, done_ms[0]))
    node.on_plant_ack(_reset_ack(CMD_RESET_ACC, done_ms[1]))
    assert node._reset_again and node._reset_done_ms is None, why
    assert node.runner.done == 0


def test_a_31013_refused_as_out_of_its_period_is_asked_again_at_once():
    node = _resetting(lockstep=True)
    node.on_plant_ack(_reset_ack(CMD_RESET_ACC, 0, MAV_RESULT_TEMPORARILY_REJECTED))
    assert node._reset_again and node.runner.phase is Phase.RESET


def test_in_real_time_the_reset_is_done_at_its_acks():
    node = _resetting(lockstep=False, last_ms=5010)
    node.on_plant_ack(_reset_ack(CMD_RESET, 5003))
    node.on_plant_ack(_reset_ack(CMD_RESET_ACC, 5004))
    assert node.runner.done == 1


@pytest.mark.parametrize("why, dt_us, tries", [
    ("the plant left lockstep (a stall): states are no longer a period apart", 33000, 0),
    ("the link moved it RESET_EXACT_TRIES times in a row", 10000, 20),
])
def test_a_reset_that_cannot_land_in_its_period_is_taken_at_its_acks(why, dt_us, tries):
    node = _resetting(lockstep=True, last_ms=5010)   # the acks came late ...
    node._last_dt_us, node._reset_tries = dt_us, tries
    node.on_plant_ack(_reset_ack(CMD_RESET, 5003))
    node.on_plant_ack(_reset_ack(CMD_RESET_ACC, 5003))
    assert node.runner.done == 1 and not node._reset_again, why   # ... and a trial starts
