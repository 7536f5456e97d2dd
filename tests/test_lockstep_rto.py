"""The lockstep resend timer (sitl_plant/firmware/lockstep.py, Rto: RFC 6298's estimator) and
the ground station's choice of an iteration's results among late copies (gcs_cli.trial_client,
docs/reliability.md), on their own."""
from __future__ import annotations

import pytest

from gcs_cli.trial_client import _results_of
from sitl_plant.firmware.lockstep import RESEND_MIN_S, RESEND_S, Rto


def test_rto_starts_conservative_and_learns_the_round_trip():
    rto = Rto(RESEND_MIN_S, RESEND_S)
    assert rto.timeout_s == RESEND_S                 # nothing measured yet
    for _ in range(50):
        rto.sample(0.004)                            # a steady 4 ms round trip
    assert rto.srtt == pytest.approx(0.004)
    assert RESEND_MIN_S <= rto.timeout_s < 0.006     # srtt + 4 rttvar, rttvar decayed
    for _ in range(50):
        rto.sample(0.0002)                           # loopback, idle: the floor holds
    assert rto.timeout_s == RESEND_MIN_S
    for _ in range(50):
        rto.sample(0.5)                              # a stalled peer: the ceiling holds
    assert rto.timeout_s == RESEND_S


def test_rto_backs_off_per_resend_and_returns_to_the_learnt_value():
    rto = Rto(0.005, 0.05)
    for _ in range(50):
        rto.sample(0.002)
    base = rto.timeout_s
    assert [rto.backoff() for _ in range(4)] == pytest.approx(
        [2 * base, 4 * base, min(0.05, 8 * base), min(0.05, 16 * base)])
    rto.reset_backoff()
    assert rto.timeout_s == base


def test_the_results_of_the_iteration_asked_for_not_a_late_copy_of_the_previous():
    late_k0 = {"ITER": 0.0, "RMSE_POS": 0.159}
    k1 = {"ITER": 1.0, "RMSE_POS": 0.083}
    assert _results_of({77958: late_k0}, 1) is None
    assert _results_of({77958: late_k0, 85960: k1}, 1) == k1
    assert _results_of({85960: k1, 77958: late_k0}, 0) == late_k0
