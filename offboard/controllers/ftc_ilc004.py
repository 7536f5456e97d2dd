"""ftc_ilc_004 (not in 004): seed 004's fixed-time payload controller in attitude mode
(ftc004.py's ftc_004_att) plus an iteration-domain feed-forward on the payload acceleration
command, a PD-ILC update (learning.py's IterativeLearner, AdaptivePdUpdate with the tanh schedule
off, a phase lead and a zero-phase Q filter, as sm_ailc's SEED000_AILC), so a campaign learns a
repeated payload trajectory (docs/controllers/ftc004.md).

Source: 004_cf4a66b9fcae3b79.txt for the law (ftc004.py); the learner is not in 004.
"""
from __future__ import annotations

import dataclasses
from typing import Any

from mavcore.model.payload import PayloadParams

from .base import Gains, Law, LearningController, PayloadController
from .ftc004 import ATT_DEFAULTS, Ftc004Att, FtcGains, payload_model_of
from .learning import AdaptivePdUpdate, IterativeLearner, LearnerReport
from .payload_cascade import model_params_of

V3 = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class FtcIlcGains(Gains):
    """The learner of ftc_ilc_004 (not in 004): PD-ILC on the payload acceleration (m/s^2)."""

    ilc_kp_1_s2: float = 2.0      # on the payload physics (docs/controllers/ftc004.md): 3+
    ilc_kd_1_s: float = 0.5       # grows the error from the 2nd iteration on
    ilc_mu: float = 1e6           # 1/m: |tanh(mu De)| = 1, a plain PD update
    ilc_lead_s: float = 0.5       # phase lead (s): the cascade's lag from a_cmd to the payload
    ilc_q_hz: float = 1.0         # zero-phase Q filter cut-off (Hz)
    sample_dt_s: float = 0.01     # the learner's grid: the offboard control period


class FtcIlc004(Ftc004Att):
    """ftc_004_att + iteration-domain feed-forward on the payload acceleration command."""

    name = "ftc_ilc_004"
    mode = "attitude"

    def __init__(self, model, gains: FtcGains, ilc: FtcIlcGains, payload_model: PayloadParams,
                 k_rot: V3 = (0.0, 0.0, 0.0)) -> None:
        self.ilc = ilc
        lead = int(round(ilc.ilc_lead_s / ilc.sample_dt_s))
        self.learner = IterativeLearner(("x", "y", "z"), ilc.sample_dt_s, AdaptivePdUpdate(
            (ilc.ilc_kp_1_s2,) * 3, (ilc.ilc_kd_1_s,) * 3, ilc.ilc_mu, False, lead, 1,
            ilc.ilc_q_hz))
        super().__init__(model, gains, payload_model, k_rot)

    def feedforward(self, t_s: float) -> V3:
        return self.learner.feedforward(t_s)   # type: ignore[return-value]

    def observe(self, t_s: float, e: V3, ev: V3) -> None:
        # learning.py's convention: e = y_d - y (a positive update raises the command)
        self.learner.record(t_s, tuple(-x for x in e), tuple(-x for x in ev))

    def begin_iteration(self, k: int) -> None:
        self.learner.begin_iteration(k)

    def end_iteration(self) -> LearnerReport:
        return self.learner.end_iteration()


def ftc_ilc_004(model_airframe: Any, **gains: Any) -> FtcIlc004:
    pm, gains = payload_model_of(gains)
    names = {f.name for f in dataclasses.fields(FtcIlcGains)}
    ilc = FtcIlcGains.build(**{k: v for k, v in gains.items() if k in names})
    model, k_rot = model_params_of(model_airframe)
    return FtcIlc004(model, FtcGains.build(**{**ATT_DEFAULTS, **{
        k: v for k, v in gains.items() if k not in names}}), ilc, pm, k_rot)


LAWS = (Law("ftc_ilc_004", 22, ftc_ilc_004, (PayloadController, LearningController)),)
__all__ = ["FtcIlc004", "FtcIlcGains", "ftc_ilc_004"]
