"""sm_ailc and sm_ailc_torque: sliding-mode feedback + adaptive ILC feed-forward (seed 000).

Source: 000_5314f29cf5a23bf2.txt, sec. 3.1 (the SMC of offboard/controllers/smc.py), sec. 3.2
(adaptive gains Gamma_P = K_P (.) tanh(mu De_k), Gamma_D = K_D (.) tanh(mu De_dot_k),
De_k = e_{k-1} - e_k) and sec. 3.3 (boxed laws):

    u_k(t) = u^s_k(t) + u^ILC_k(t)
    u^ILC_{k+1}(t) = u^ILC_k(t) + K_P (.) tanh(mu De_k(t)) e_k(t) + K_D (.) tanh(mu De_dot_k(t)) e_dot_k(t)

with 000 sec. 5's K_P = 0.1 I, K_D = 10 I, mu = 1 (K_P multiplies the error e, K_D its rate).

Reconstruction notes (see also offboard/controllers/learning.py):
- Units: u^ILC is added per channel in *acceleration* units (m/s^2 to the translational
  command, rad/s^2 to the attitude command, i.e. divided by m or I_ii), so K_P, K_D are in
  1/s^2 and 1/s whatever the airframe; 000 leaves the units of its gains open. mu is in 1/m
  (1/rad) since it multiplies an error.
- tanh as a gain magnitude (|tanh|), e_{-1} = 0 (learning starts in iteration 0); the literal
  signed form is available (``signed_schedule=True``).
- Channels: attitude mode learns x, y, z (the translational command); torque mode learns x, y,
  z, phi, theta, psi. 000's output vector is (z, phi, theta, psi); x, y are added because 000
  says the x and y errors fall "as the ILC learns the appropriate attitude commands", which in
  our cascade happens through the translational command.

Deviations from 000 in the chosen set ``SEED000_AILC`` (the defaults stay 000's K_P 0.1,
K_D 10, mu 1, which diverge on seed000: docs/controllers/sm_ailc.md), all standard ILC practice:
- Phase lead (``lead_samples`` 30 = 0.3 s): the update at t uses e_k(t + 0.3 s). Chosen from
  the measured response T of the closed loop (SMC + the plant's cascade) from a feed-forward
  acceleration pulse to the position error: its phase is about -90 deg at 0.2 Hz, -140 at
  0.5 Hz and -220 deg at 1 Hz (x, y; z -50 / -100 / -142). PD (K_D/K_P = 0.5 s) plus 0.3 s lead
  keeps the phase of L T within about +-45 deg from 0.1 to 2 Hz on every channel, so each
  frequency there is learned in the right direction. The lead is mostly the SMC's slow
  error dynamics (vanishing stiffness of the |s|^alpha law near s = 0), not transport delay.
- Zero-phase Q filter (``q_cutoff_hz`` 1.0): forward-backward 2nd-order Butterworth of the
  update; above ~2 Hz the learning phase is no longer controlled and, unfiltered, those
  components grow slowly from trial to trial.
- ``k_z_scale`` 2: the z channel's K_P, K_D doubled; its measured |T| at 0.1 Hz is ~3x smaller
  than x, y (the altitude SMC is stiffer at its larger errors), so equal gains learn z slower.
- mu = 50 1/m: |tanh(mu De)| ~ 1 while the error changes by more than ~2 cm per trial (a plain
  PD-ILC), 000's "fine-tune gently" below that. With mu = 1 (000) the schedule is ~0.01 on
  centimetre errors and learning stalls; mu = 1e6 (schedule off) drifts up after k = 6.
Like every law of 000's form, any e_k with e_k = e_{k-1} is a fixed point of the update
(Gamma = 0): it converges to "error stops changing", not to "error zero".

The learner's memory persists across reset(); begin_iteration(k) / end_iteration() bracket a
trial (studies.harness.run_campaign, or the offboard node between plant resets).
"""
from __future__ import annotations

import dataclasses
from typing import Any

from .base import Gains, Law, LearningController, ModelParams
from .learning import AdaptivePdUpdate, IterativeLearner, LearnerReport
from .smc import ATT_CHANNELS, POS_CHANNELS, TORQUE_GAINS, Smc, SmcGains, SmcTorque


@dataclasses.dataclass(frozen=True)
class AilcGains(Gains):
    """Defaults: the chosen set that learns (SEED000_AILC below); PAPER_AILC holds 000's own
    K_P 0.1, K_D 10, mu 1, which stall or diverge on the plant (docs/controllers/sm_ailc.md),
    so a user who runs sm_ailc without gains gets a learner that learns."""

    k_p_1_s2: float = 2.0       # chosen; 000 sec. 5: K_P = 0.1 I
    k_d_1_s: float = 1.0        # chosen; 000 sec. 5: K_D = 10 I
    mu: float = 50.0            # chosen (1/m); 000 sec. 5: mu = 1
    signed_schedule: bool = False
    lead_samples: int = 30      # phase lead (samples of sample_dt_s, 0.3 s at 100 Hz); not in 000
    q_window: int = 1           # moving-average Q filter (samples); not in 000
    q_cutoff_hz: float = 1.0    # zero-phase Butterworth Q filter (Hz, 0 = off); not in 000
    k_z_scale: float = 2.0      # z channel's K_P, K_D multiplied by this; not in 000
    sample_dt_s: float = 0.01   # the learner's grid: the offboard control period
    lead_s: float = 0.0         # the lead in seconds (> 0: replaces lead_samples on any grid)


# Chosen on seed000 (docs/controllers/sm_ailc.md): PD learning filter with a 0.3 s lead, phased
# against the *measured* ff-to-error response of the closed loop (L T within +-45 deg from 0.1
# to 2 Hz); z gains x2 (its measured |T| is ~3x smaller at 0.1 Hz); mu = 50 1/m: full gain
# while the error changes by more than ~2 cm per trial, 000's gentle end game below; Q at 1 Hz.
SEED000_AILC = {"k_p_1_s2": 2.0, "k_d_1_s": 1.0, "k_z_scale": 2.0, "mu": 50.0,
                "lead_samples": 30, "q_cutoff_hz": 1.0}
# For actuators that do not saturate (seed000_ideal, 000's unlimited-actuator assumption):
# SEED000_AILC with the tanh schedule off (mu 1e6 1/m: |tanh| = 1 for any change > 1 um). The
# schedule makes every e_k = e_{k-1} a fixed point, so learning stalls at ~5 cm; without rotor
# saturation the plain PD update keeps converging (docs/controllers/results-seed000.md), on
# seed000 it drifts up after k = 5 (saturation), which is why the defaults keep mu = 50.
IDEAL_ACTUATOR_AILC = {**SEED000_AILC, "mu": 1e6}
# 000 sec. 5's learning gains, with none of the additions (lead, Q filter, z scaling).
PAPER_AILC = {"k_p_1_s2": 0.1, "k_d_1_s": 10.0, "mu": 1.0, "lead_samples": 0, "lead_s": 0.0,
              "q_cutoff_hz": 0.0, "k_z_scale": 1.0}
# sm_ailc_torque's defaults (docs/controllers/sm_ailc.md, "Torque mode"): SEED000_AILC with
# the lead in seconds (0.3 s on any grid: 75 samples at 250 Hz, the rate torque mode is meant
# for) and mu 20 1/m (mu 50 drifts up from k = 4 in torque mode, 0.11 -> 0.16 m at k = 13).
TORQUE_AILC = {**SEED000_AILC, "lead_s": 0.3, "mu": 20.0}
TORQUE_RATE_HZ = 250.0   # the offboard rate the torque-mode defaults were chosen at


def _split(gains: dict[str, Any]) -> tuple[SmcGains, AilcGains]:
    ailc_names = {f.name for f in dataclasses.fields(AilcGains)}
    smc_part = {k: v for k, v in gains.items() if k not in ailc_names}
    return (SmcGains.build(**smc_part),
            AilcGains.build(**{k: v for k, v in gains.items() if k in ailc_names}))


class _Learning:
    """Mixin: the learner behind Smc's feedforward / observe hooks."""

    learner: IterativeLearner

    def _make_learner(self, channels: tuple[str, ...], a: AilcGains) -> None:
        scale = tuple(a.k_z_scale if ch == "z" else 1.0 for ch in channels)
        self.ailc = a
        # lead_s: the same lead in time whatever the grid (the node sets the grid to its
        # control period, 1 / OFB_RATE_HZ, so a lead in samples would change with the rate).
        lead = int(round(a.lead_s / a.sample_dt_s)) if a.lead_s > 0.0 else a.lead_samples
        self.learner = IterativeLearner(channels, a.sample_dt_s, AdaptivePdUpdate(
            tuple(a.k_p_1_s2 * f for f in scale), tuple(a.k_d_1_s * f for f in scale), a.mu,
            a.signed_schedule, lead, a.q_window, a.q_cutoff_hz))

    def begin_iteration(self, k: int) -> None:
        self.learner.begin_iteration(k)

    def end_iteration(self) -> LearnerReport:
        return self.learner.end_iteration()


class SmAilc(_Learning, Smc):
    name = "sm_ailc"
    mode = "attitude"

    def __init__(self, model: ModelParams, gains: SmcGains, ailc: AilcGains) -> None:
        self._make_learner(POS_CHANNELS, ailc)
        Smc.__init__(self, model, gains)

    def feedforward(self, t_s: float) -> tuple[float, ...]:
        return self.learner.feedforward(t_s) + (0.0, 0.0, 0.0)

    def observe(self, t_s: float, e: tuple[float, ...], e_dot: tuple[float, ...]) -> None:
        self.learner.record(t_s, e[:3], e_dot[:3])


class SmAilcTorque(_Learning, SmcTorque):
    name = "sm_ailc_torque"
    mode = "torque"

    def __init__(self, model: ModelParams, gains: SmcGains, ailc: AilcGains) -> None:
        self._make_learner(POS_CHANNELS + ATT_CHANNELS, ailc)
        SmcTorque.__init__(self, model, gains)

    def feedforward(self, t_s: float) -> tuple[float, ...]:
        return self.learner.feedforward(t_s)

    def observe(self, t_s: float, e: tuple[float, ...], e_dot: tuple[float, ...]) -> None:
        self.learner.record(t_s, e, e_dot)


def sm_ailc(model_airframe: Any, **gains: Any) -> SmAilc:
    return SmAilc(ModelParams.of(model_airframe), *_split(gains))


def sm_ailc_torque(model_airframe: Any, **gains: Any) -> SmAilcTorque:
    """Defaults: feedback TORQUE_GAINS (as smc_torque), learning TORQUE_AILC; meant for the
    offboard at TORQUE_RATE_HZ (docs/controllers/sm_ailc.md, "Torque mode")."""
    return SmAilcTorque(ModelParams.of(model_airframe),
                        *_split({**TORQUE_GAINS, **TORQUE_AILC, **gains}))


LAWS = (Law("sm_ailc", 8, sm_ailc, (LearningController,)),
        Law("sm_ailc_torque", 9, sm_ailc_torque, (LearningController,)))
