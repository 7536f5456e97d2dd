"""The trial protocol of the offboard node: COMMAND_LONG 31012 on compid 191 (load, start
iteration k, abort, reset the learner, status) and the plant's acks the node waits for.

A mixin of offboard.node.OffboardNode (it uses the node's runner, link, parameters and
learner); kept apart so that node.py is the tick and its I/O. The protocol is specified in
docs/protocol.md.
"""
from __future__ import annotations

import logging
import math
import time

from pymavlink.dialects.v20 import common as mavlink
from pymavlink.dialects.v20.common import (MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED,
                                           MAV_RESULT_IN_PROGRESS,
                                           MAV_RESULT_TEMPORARILY_REJECTED,
                                           MAV_RESULT_UNSUPPORTED, MAV_SEVERITY_ERROR,
                                           MAV_SEVERITY_WARNING)

from offboard.payload_link import tracked
from offboard.trial import START_FLY_BACK, START_NOW, START_SIM_RESET, Phase
from mavcore.wire import (ACT_ABORT, ACT_LOAD, ACT_RESET_LEARNER, ACT_START, ACT_STATUS,
                          CMD_LOCKSTEP, CMD_RESET, CMD_RESET_ACC, CMD_TRIAL,
                          MAV_RESULT_CANCELLED)

log = logging.getLogger("offboard")
# In lockstep a reset the link moved is asked again (_reset_acked); after this many attempts in
# a row it is taken as it came, so a trial always starts.
RESET_EXACT_TRIES = 20


class TrialProtocol:
    def on_command(self, msg) -> None:
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if msg.command == mavlink.MAV_CMD_PREFLIGHT_STORAGE:
            self._storage(msg, sender)
            return
        if msg.command != CMD_TRIAL:
            self.ack(sender, msg.command, MAV_RESULT_UNSUPPORTED)
            return
        action = msg.param1
        if action == ACT_LOAD:
            try:
                text = self.build()
            except (ValueError, TypeError, KeyError) as exc:
                self.notify(f"load failed: {exc}", MAV_SEVERITY_ERROR)
                log.warning("load failed: %s", exc)
                self.ack(sender, CMD_TRIAL, MAV_RESULT_DENIED)
                return
            self.notify(f"loaded {text}"[:50])
            self.ack(sender, CMD_TRIAL, MAV_RESULT_ACCEPTED)
        elif action == ACT_START:
            self._start(msg, sender)
        elif action == ACT_ABORT:
            if self.start_request is not None:
                self.ack(self.start_request, CMD_TRIAL, MAV_RESULT_CANCELLED)
                self.start_request = None
            self.runner.abort()
            self.ack(sender, CMD_TRIAL, MAV_RESULT_ACCEPTED)
        elif action == ACT_RESET_LEARNER:
            self.controller = None
            self._memory_pending = False   # a reset learner starts empty, not from the file
            self.build()
            self.ack(sender, CMD_TRIAL, MAV_RESULT_ACCEPTED)
            self.notify("learner reset")
        elif action == ACT_STATUS:
            self.ack(sender, CMD_TRIAL, MAV_RESULT_ACCEPTED)
            learner = self._learner()   # learned=N: its memory holds iterations 0 .. N-1
            self.notify(f"{self.runner.phase.value} k={self.runner.iteration} clamp={self.clamped}"
                        + (f" learned={learner.iteration}" if learner is not None else ""))
        else:
            self.ack(sender, CMD_TRIAL, MAV_RESULT_DENIED)

    def _flying(self) -> bool:
        """A START is being answered or an iteration is under way (switch, reset, fly-back,
        run)."""
        return self.start_request is not None or self.runner.phase in (
            Phase.RUN, Phase.APPROACH, Phase.SWITCH, Phase.RESET)

    def _storage(self, msg, sender) -> None:
        """MAV_CMD_PREFLIGHT_STORAGE with param1 = 2, PX4's "reset to defaults": every
        parameter back to the value this process started with (its defaults and command-line
        overrides), so that one ground station's settings do not carry over into the next
        campaign on a shared offboard. Refused while an iteration flies; the offboard keeps no
        parameter file, so param1 0 (load) and 1 (save) are UNSUPPORTED."""
        if msg.param1 != 2:
            self.ack(sender, msg.command, MAV_RESULT_UNSUPPORTED)
            return
        if self._flying():
            self.notify("parameter reset refused: an iteration is running", MAV_SEVERITY_WARNING)
            self.ack(sender, msg.command, MAV_RESULT_TEMPORARILY_REJECTED)
            return
        n = self.params.reset_to_start()
        self.ack(sender, msg.command, MAV_RESULT_ACCEPTED)
        self.notify(f"parameters reset ({n} changed)")

    def _start(self, msg, sender) -> None:
        k, mode = msg.param2, msg.param3
        if not (math.isfinite(k) and k >= 0 and k == int(k)) or mode not in (
                START_NOW, START_FLY_BACK, START_SIM_RESET):
            self.notify("start: param2 = iteration >= 0, param3 = 0 now, 1 fly-back, 2 reset",
                        MAV_SEVERITY_ERROR)
            self.ack(sender, CMD_TRIAL, MAV_RESULT_DENIED)
            return
        flying = self._flying()
        if flying and self.runner.iteration == int(k):
            # the START being flown, again (a duplicated datagram, or the ground station's
            # retransmission after a lost ack; docs/reliability.md): say so and fly on
            self.start_request = sender
            self.ack(sender, CMD_TRIAL, MAV_RESULT_IN_PROGRESS, 0)
            return
        if getattr(msg, "confirmation", 0) > 0 and self.finished is not None and \
                self.finished[0] == int(k):
            self._send_result(sender)     # a retransmission of one flown already: its result
            return
        if flying:
            self.notify("start refused: an iteration is running (abort it first)",
                        MAV_SEVERITY_WARNING)
            self.ack(sender, CMD_TRIAL, MAV_RESULT_TEMPORARILY_REJECTED)
            return
        if self.est is None or self.telemetry_lost:
            self.notify("start refused: no telemetry from the plant", MAV_SEVERITY_WARNING)
            self.ack(sender, CMD_TRIAL, MAV_RESULT_TEMPORARILY_REJECTED)
            return
        if not self.plant_armed:
            self.notify("start refused: vehicle not armed (arm and take off first)",
                        MAV_SEVERITY_WARNING)
            self.ack(sender, CMD_TRIAL, MAV_RESULT_TEMPORARILY_REJECTED)
            return
        if self.params.version != self._built_version:
            try:
                self.build()
            except (ValueError, TypeError, KeyError) as exc:
                self.notify(f"start refused: {exc}"[:50], MAV_SEVERITY_ERROR)
                self.ack(sender, CMD_TRIAL, MAV_RESULT_DENIED)
                return
        if self.law.payload and self.est.payload is None:
            self.notify(f"start refused: {self.law.name} carries a payload and the vehicle has "
                        "none (no ODOMETRY from component 169): fly a scenario with a "
                        "[payload] table, such as seed004_helix", MAV_SEVERITY_ERROR)
            self.ack(sender, CMD_TRIAL, MAV_RESULT_DENIED)
            return
        est = self.est
        self.runner.begin(int(k), int(mode), est.t_s,
                          tracked(est) if self.law.payload else est)
        self._run_started = None
        self.finished = None   # a retransmission of this START must not get the last result
        self.start_request = sender
        self.ack(sender, CMD_TRIAL, MAV_RESULT_IN_PROGRESS, 0)
        self._next_progress = time.monotonic() + 0.5

    def _reset_acked(self) -> None:
        """Every part of the reset is acked. In lockstep the trial starts at the first state
        after the reset's period if the plant did every part in the period of the state the
        reset was asked in (that period flew the reset's own setpoint) and no later state has
        been flown yet (the acks were not late); otherwise a lost, reordered or late datagram
        moved it, and it is asked again at the next state, so every trial starts alike. A plant
        that left lockstep (a stall beyond its timeout: states no longer a period apart) runs
        in real time, where no reset lands in the period it was asked in: the reset is taken at
        its acks then, as it is after RESET_EXACT_TRIES attempts in a row."""
        in_lockstep = self.lockstep_on and self._last_dt_us == self.lockstep_period_us
        if not in_lockstep or self._reset_tries >= RESET_EXACT_TRIES:
            self.runner.reset_done(self.est.t_s if self.est else 0.0)
        elif self._reset_ms == {self._reset_tick_ms} and \
                self.last_stamp_us // 1000 == self._reset_tick_ms:
            self._reset_done_ms = self._reset_tick_ms   # tick(): RUN from the next state
        else:
            self._reset_again = True

    def on_plant_ack(self, msg) -> None:
        if msg.command in (CMD_RESET, CMD_RESET_ACC) and self.runner.phase is Phase.RESET:
            if msg.result == MAV_RESULT_ACCEPTED:
                self._reset_acks.discard(msg.command)
                self._reset_ms.add(msg.result_param2)   # the sim time (ms) it was done at
                if not self._reset_acks:   # every part of this reset is done
                    self._reset_acked()
            elif msg.command == CMD_RESET or msg.result != MAV_RESULT_TEMPORARILY_REJECTED:
                self.runner.abort()
                self._fail(f"the plant refused the reset (command {msg.command}, result "
                           f"{msg.result})")
            else:   # 31013 TEMPORARILY_REJECTED: not in its 31010's period: asked again
                self._reset_again = True
        elif msg.command == CMD_LOCKSTEP:
            self.lockstep_on = msg.result == MAV_RESULT_ACCEPTED
            if self.lockstep_on:
                self.lockstep_period_us = self._lockstep_asked_us
            elif not self.lockstep_refused:
                self.lockstep_refused = True   # a refusal is final: no more requests
                log.error("plant refused lockstep (result %d); running on its clock",
                          msg.result)
                self.notify(f"offboard: lockstep refused ({msg.result}); real time",
                            MAV_SEVERITY_WARNING)
        elif msg.command == mavlink.MAV_CMD_DO_SET_MODE and msg.result != MAV_RESULT_ACCEPTED:
            log.info("plant refused OFFBOARD (result %d); retrying", msg.result)
