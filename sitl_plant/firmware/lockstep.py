"""Lockstep with an offboard peer: the plant advances one period per setpoint received.

Handshake (docs/architecture.md "Lockstep"): the peer enables it with COMMAND_LONG 31011
(param1 1, param2 period µs); the plant acks, then for each period k sends ODOMETRY stamped
t_k = sim time (µs) to the peer and waits for a setpoint stamped t_k (time_boot_ms == t_k // 1000,
or time_usec == t_k) before advancing to t_k + period. No setpoint within the timeout (wall
seconds): the plant leaves lockstep, says so, and runs on in real time.

Pacing, as PX4's lockstep is paced by its simulator at PX4_SIM_SPEED_FACTOR (1 by default): with
SIM_SPEED_FAC = F > 0 the ODOMETRY of t_k is not sent before the wall clock reaches
(t_k - t_a) / F past the anchor (t_a, its wall time), so an idle peer that answers at once runs
the vehicle at F times real time, a person can fly it by hand (COM_DISARM_PRFLT's 10 s are 10 s),
and a slow peer only makes it slower. The anchor is set when lockstep starts and whenever F
changes, and moves to now when a period comes more than RESYNC_S late (a stalled peer): no
burst to catch up. F = 0 is the old behaviour, as fast as the peer answers: spawned campaigns,
benchmarks and tests ask for it (docs/architecture.md "Time").
"""
from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING

from sitl_plant.firmware.commander import SEVERITY_INFO, SEVERITY_WARNING
from sitl_plant.firmware.telemetry import odometry_frame

if TYPE_CHECKING:
    from mavcore.link import Link
    from sitl_plant.simulator import Plant

log = logging.getLogger("sitl_plant.lockstep")

# Waits are cut into slices this long: a signal handler only sets `running = False` and select()
# resumes after it (PEP 475), so the slice is how long a stop can take.
STOP_SLICE_S = 0.02
# A paced loop (lockstep at SIM_SPEED_FAC > 0, and the real-time loop of sitl_plant/simulator.py)
# that falls this far behind its wall schedule (s) starts it again from now instead of catching
# up in a burst.
RESYNC_S = 0.25
# Loss tolerance (docs/reliability.md): while the period's setpoint has not come, the period's
# state is sent again (the same stamp and state: the peer answers a repeat with its setpoint for
# that stamp again, so a lost datagram in either direction costs one resend, never the
# iteration); the timeout still ends lockstep when the peer is gone. The resend comes after a
# retransmission timeout learnt from the exchange's own round trips as TCP does (RFC 6298:
# srtt + 4 rttvar, sampled only on periods answered without a resend, Karn's rule), within
# RESEND_MIN_S..RESEND_S: a few ms on loopback, where a fixed 50 ms made a 10 % lossy
# campaign 30x slower than a clean one, and longer for a slow law or a far peer. An early resend
# costs a duplicate the peer answers from its cache, never a result.
RESEND_S = 0.05
RESEND_MIN_S = 0.005


class Rto:
    """Retransmission timeout from measured round trips (RFC 6298, 2.2-2.5): srtt, rttvar with
    gains 1/8 and 1/4, timeout srtt + 4 rttvar within lo..hi; doubled on each resend of one
    period (backoff, up to hi) and learnt again at the next clean round trip."""

    def __init__(self, lo: float, hi: float) -> None:
        self.lo, self.hi = lo, hi
        self.srtt: float | None = None
        self.rttvar = 0.0
        self.timeout_s = hi           # before the first measurement: the conservative bound
        self._base = hi

    def sample(self, rtt_s: float) -> None:
        if self.srtt is None:
            self.srtt, self.rttvar = rtt_s, rtt_s / 2.0
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt_s)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt_s
        self._base = min(self.hi, max(self.lo, self.srtt + 4.0 * self.rttvar))
        self.timeout_s = self._base

    def backoff(self) -> float:
        """The timeout for the next resend of the same period (doubled, up to hi)."""
        self.timeout_s = min(self.hi, 2.0 * self.timeout_s)
        return self.timeout_s

    def reset_backoff(self) -> None:
        self.timeout_s = self._base


class Lockstep:
    def __init__(self, plant: "Plant", timeout_s: float):
        self.plant = plant
        self.timeout_s = timeout_s
        self.active = False
        self.link: "Link | None" = None
        self.period_us = 10000
        self.waiting_for_us: int | None = None
        self.arrived = False
        self.periods = 0
        self._anchor: tuple[float, int, float] | None = None   # (wall s, sim µs, factor)
        self._sent = False          # the lockstep ODOMETRY of waiting_for_us has gone out
        self.resends = 0            # periods' states sent again (a lost or late datagram)
        self.rto = Rto(RESEND_MIN_S, RESEND_S)

    def enable(self, link: "Link", period_us: int) -> None:
        if self.active and self.link is link:
            # A repeated request (the peer retries until acked) must not restart the period we
            # wait in; a new period (the peer's rate changed) applies from the next advance.
            if self.period_us != period_us:
                self.period_us = period_us
                self.plant.notify(SEVERITY_INFO, f"Lockstep period now {period_us} us")
            return
        self.active, self.link, self.period_us = True, link, period_us
        self.waiting_for_us, self.arrived = None, False
        self._anchor = None
        self.plant.notify(SEVERITY_INFO, f"Lockstep on: period {period_us} us")

    def disable(self, why: str) -> None:
        if self.active:
            self.active = False
            self.plant.notify(SEVERITY_WARNING, f"Lockstep off ({why}); real time")
        self.waiting_for_us = None

    def _due(self, factor: float) -> bool:
        """Whether the wall clock has reached the next ODOMETRY's time at `factor` (module
        docstring); if not, handle input for at most a stop slice and say no."""
        p, now = self.plant, time.monotonic()
        anchor = self._anchor
        if anchor is None or anchor[2] != factor:
            self._anchor = (now, p.sim_us, factor)
            return True
        due = anchor[0] + (p.sim_us - anchor[1]) * 1e-6 / factor
        if now < due:
            p.poll(min(due - now, STOP_SLICE_S))
            return False
        if now - due > RESYNC_S:     # stalled (a slow peer, a paused process): start again
            self._anchor = (now, p.sim_us, factor)
        return True

    def setpoint_arrived(self, stamp_us: int) -> None:
        t = self.waiting_for_us
        if t is not None and (stamp_us == t or stamp_us // 1000 == t // 1000):
            self.arrived = True

    def stale(self, stamp_us: int) -> bool:
        """A setpoint stamped for a period already flown (late, repeated or reordered on the
        way): flying it now would change the result, so the caller drops it."""
        t = self.waiting_for_us
        return self.active and t is not None and 0 <= stamp_us and stamp_us // 1000 < t // 1000

    def _send_state(self) -> None:
        p = self.plant
        if p.payload is not None:   # the payload's first: a peer has both on the vehicle's
            p.payload_component.send(self.link)
        self.link.send_own_frame(odometry_frame(p, self.link.mav))

    def cycle(self) -> None:
        """One lockstep period: send the state, wait for its setpoint, advance."""
        p = self.plant
        if self.waiting_for_us is None:
            # From here a setpoint for this state counts. (The exchange's link carries no
            # ODOMETRY stream while lockstep runs: Plant.send_telemetry.)
            self.waiting_for_us, self.arrived, self._sent = p.sim_us, False, False
        if not self._sent:
            factor = p.speed_factor
            if factor > 0.0:
                if not self._due(factor):
                    return
            else:
                self._anchor = None   # unpaced; pacing again starts a new schedule
            self._send_state()
            self._sent = True
            now = time.monotonic()
            self._sent_at, self._resent = now, False
            self.rto.reset_backoff()
            self._deadline = now + self.timeout_s
            self._resend_at = now + self.rto.timeout_s
        while not self.arrived and self.active and p.running:
            now = time.monotonic()
            remaining = self._deadline - now
            if remaining <= 0:
                self.disable(f"no setpoint for {self.timeout_s:g} s")
                return
            if now >= self._resend_at:
                self._send_state()
                self.resends += 1
                self._resent = True
                self._resend_at = now + self.rto.backoff()
            p.poll(min(remaining, self._resend_at - now, STOP_SLICE_S))  # SIGINT: no waiting
        if not self.active or not self.arrived:
            return
        if not self._resent:
            self.rto.sample(time.monotonic() - self._sent_at)
        p.advance_to(self.waiting_for_us + self.period_us)
        self.periods += 1
        p.send_telemetry()
        self.waiting_for_us = None
