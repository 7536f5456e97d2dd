"""Iterative-learning memory: u_k(t) on a trial's sample grid, and its update laws.

A trial (iteration k) runs from t = 0; sample i holds t = i * dt_s (index = round(t / dt_s)).
During a trial the law asks ``feedforward(t)`` for u_k(t) and reports ``record(t, e, e_dot,
applied)``; ``end_iteration()`` forms u_{k+1} and returns a ``LearnerReport``. The memory
survives ``reset()`` of the law; ``save``/``load`` (offboard/controllers/learner_io.py, the one
I/O module) keep it between processes so the offboard node can carry it across trials and a GCS
can snapshot it.

Update laws:

- ``AdaptivePdUpdate`` (000 sec. 3.2-3.3, boxed law):
  u_{k+1}(t) = u_k(t) + K_P (.) tanh(mu De_k(t)) e_k(t) + K_D (.) tanh(mu De_dot_k(t)) e_dot_k(t),
  De_k = e_{k-1} - e_k, with e_{-1} = 0. Reconstruction: 000's text says tanh "applies the full
  nominal gain" for large De and "reduces" it for small De, i.e. a gain *magnitude*; the signed
  product anti-learns whenever the error grows. ``signed=False`` (default) uses |tanh(.)|,
  ``signed=True`` the literal product. Optional, off by default, standard ILC practice not in
  000: ``lead_samples`` (use e_k(t + lead dt): a phase lead for the closed loop's lag),
  ``q_cutoff_hz`` (zero-phase Q filter: forward-backward 2nd-order Butterworth low-pass of the
  update) and ``q_window`` (centred moving average of the update, the older zero-phase Q filter).
- ``OnlineUpdate`` (001 eqs. 18, 22-23): online ILC stores the input actually applied in trial
  k, u_{k}(t) + K_on e_k(t) + ..., as u_{k+1}(t); the PD part is computed by the law itself.
  Optional (not in 001): ``q_cutoff_hz`` / ``q_window``, the same Q filters on what is stored.

Why a Q filter at all: with a Q filter the iteration map is u_{k+1} = Q (I - L T) u_k + ...
(offline) or u_{k+1} = Q S u_k + ... (online, S the feedback loop's sensitivity); without one
(Q = 1) every frequency where |1 - L T| >= 1 or |S| >= 1 grows from trial to trial. Bode's
integral forces |S| > 1 somewhere for a loop of relative degree >= 2 (any quadrotor cascade),
so 001's unfiltered online ILC diverges slowly in a sampled loop with actuator lag.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence


class LearnerReport(NamedTuple):
    """What one iteration learned (RMS over the trial's samples)."""

    iteration: int
    samples: int
    u_rms: tuple[float, ...]          # per channel, of u_{k+1} (units of the channel's input)
    update_rms: tuple[float, ...]     # per channel, of u_{k+1} - u_k
    error_rmse: tuple[float, ...]     # per channel, of e_k
    error_rmse_total: float           # sqrt(sum over channels of error_rmse^2)


class AdaptivePdUpdate(NamedTuple):
    """000's adaptive PD-ILC update; gains per channel (same units as the channel's input per
    unit of error / error rate)."""

    kp: tuple[float, ...]
    kd: tuple[float, ...]
    mu: float = 1.0
    signed: bool = False
    lead_samples: int = 0
    q_window: int = 1
    q_cutoff_hz: float = 0.0          # 0: no Butterworth Q filter

    def delta(self, e: Sequence[float], ed: Sequence[float], e_prev: Sequence[float],
              ed_prev: Sequence[float], c: int, dt_s: float = 0.0) -> list[float]:
        """u_{k+1} - u_k of channel c (before the saturation projection); dt_s: the grid's
        period, needed only by the Butterworth Q filter."""
        n, lead, mu = len(e), self.lead_samples, self.mu
        out = [0.0] * n
        for i in range(n):
            j = min(n - 1, i + lead)
            gp = math.tanh(mu * (e_prev[j] - e[j]))
            gd = math.tanh(mu * (ed_prev[j] - ed[j]))
            if not self.signed:
                gp, gd = abs(gp), abs(gd)
            out[i] = self.kp[c] * gp * e[j] + self.kd[c] * gd * ed[j]
        return q_filter(out, self.q_window, self.q_cutoff_hz, dt_s)


class OnlineUpdate(NamedTuple):
    """001's online ILC: the next feed-forward is the input applied in this trial, optionally
    low-passed by a Q filter (not in 001): zero-phase Butterworth at q_cutoff_hz and / or a
    centred moving average of q_window samples."""

    q_window: int = 1
    q_cutoff_hz: float = 0.0


def q_filter(x: list[float], window: int, cutoff_hz: float, dt_s: float) -> list[float]:
    """The Q filter of an update: moving average (window > 1), then zero-phase low-pass
    (cutoff_hz > 0); both off = copy."""
    y = moving_average(x, window)
    return zero_phase_lowpass(y, cutoff_hz, dt_s) if cutoff_hz > 0.0 else y


def _biquad_lowpass(cutoff_hz: float, dt_s: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """2nd-order Butterworth low-pass by the bilinear transform with pre-warping: (b, a)."""
    k = math.tan(math.pi * min(cutoff_hz * dt_s, 0.49))
    q = math.sqrt(2.0)
    norm = 1.0 / (1.0 + q * k + k * k)
    b0 = k * k * norm
    return (b0, 2.0 * b0, b0), (1.0, 2.0 * (k * k - 1.0) * norm, (1.0 - q * k + k * k) * norm)


def _lfilter(b: tuple[float, ...], a: tuple[float, ...], x: list[float]) -> list[float]:
    """Direct-form II transposed biquad, started in steady state for the constant x[0]."""
    if not x:
        return []
    x0 = x[0]      # steady state of the constant input x0 (unit DC gain: y = x0)
    z1, z2 = (1.0 - b[0]) * x0, (b[2] - a[2]) * x0
    out = []
    for v in x:
        y = b[0] * v + z1
        z1 = b[1] * v - a[1] * y + z2
        z2 = b[2] * v - a[2] * y
        out.append(y)
    return out


def zero_phase_lowpass(x: Sequence[float], cutoff_hz: float, dt_s: float) -> list[float]:
    """Forward-backward 2nd-order Butterworth (as scipy.signal.filtfilt with padtype 'odd'):
    zero phase, |Q(f)| = 1 / (1 + (f / cutoff)^4). The ends are padded by odd reflection over
    3 time constants so that the learned input is not pulled towards 0 at t = 0 and t = T."""
    x = list(x)
    n = len(x)
    if n < 3 or not cutoff_hz > 0.0:
        return x
    pad = min(n - 1, max(3, int(round(3.0 / (cutoff_hz * dt_s)))))
    ext = ([2.0 * x[0] - x[i] for i in range(pad, 0, -1)] + x
           + [2.0 * x[-1] - x[n - 2 - i] for i in range(pad)])
    b, a = _biquad_lowpass(cutoff_hz, dt_s)
    y = _lfilter(b, a, ext)
    y = _lfilter(b, a, y[::-1])[::-1]
    return y[pad:pad + n]


def moving_average(x: list[float], window: int) -> list[float]:
    """Centred moving average over window samples (shrinking at the ends); window 1 = copy."""
    if window <= 1 or not x:
        return list(x)
    h, n = window // 2, len(x)
    pre = [0.0]
    for v in x:
        pre.append(pre[-1] + v)
    return [(pre[min(n, i + h + 1)] - pre[max(0, i - h)]) / (min(n, i + h + 1) - max(0, i - h))
            for i in range(n)]


def _rms(x: Sequence[float]) -> float:
    return math.sqrt(sum(v * v for v in x) / len(x)) if x else 0.0


class IterativeLearner:
    """Per-channel memory u_k on the grid t_i = i dt_s, updated between trials."""

    def __init__(self, channels: Sequence[str], dt_s: float,
                 update: AdaptivePdUpdate | OnlineUpdate) -> None:
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        self.channels, self.dt_s, self.update = tuple(channels), float(dt_s), update
        self.iteration = 0
        self.u: list[list[float]] = [[] for _ in self.channels]
        self._e_prev: list[list[float]] = [[] for _ in self.channels]
        self._ed_prev: list[list[float]] = [[] for _ in self.channels]
        self._clear_trial()

    def _clear_trial(self) -> None:
        nc = len(self.channels)
        self._e: list[list[float]] = [[] for _ in range(nc)]
        self._ed: list[list[float]] = [[] for _ in range(nc)]
        self._applied: list[list[float]] = [[] for _ in range(nc)]

    def index(self, t_s: float) -> int:
        """Sample index of trial time t_s (s): round(t / dt); negative times map to 0."""
        return max(0, int(round(t_s / self.dt_s))) if t_s - t_s == 0.0 else 0

    def begin_iteration(self, k: int) -> None:
        """Start trial k (its records are cleared; the memory u_k is kept)."""
        self.iteration = int(k)
        self._clear_trial()

    def feedforward(self, t_s: float) -> tuple[float, ...]:
        """u_k(t) per channel (0 where nothing has been learned)."""
        i = self.index(t_s)
        return tuple(u[i] if i < len(u) else 0.0 for u in self.u)

    def record(self, t_s: float, e: Sequence[float], e_dot: Sequence[float],
               applied: Sequence[float] | None = None) -> None:
        """Tracking error e, its rate e_dot and (online ILC) the applied input, at t_s."""
        i = self.index(t_s)
        nc = len(self.channels)
        for store, vals in ((self._e, e), (self._ed, e_dot), (self._applied, applied)):
            if vals is None:
                continue
            for c in range(nc):
                col, x = store[c], vals[c]
                v = x if x - x == 0.0 else 0.0
                if i < len(col):
                    col[i] = v
                elif i == len(col):   # the common case: the next sample
                    col.append(v)
                else:
                    col.extend([col[-1] if col else 0.0] * (i - len(col)))  # hold over gaps
                    col.append(v)

    def end_iteration(self) -> LearnerReport:
        """Form u_{k+1} from this trial's records; the report says what was learned."""
        n = len(self._e[0]) if self._e else 0
        new_u, upd = [], []
        for c in range(len(self.channels)):
            old = (self.u[c] + [0.0] * n)[:n] if n else list(self.u[c])
            if isinstance(self.update, OnlineUpdate):
                applied = self._applied[c]
                q = q_filter(applied, self.update.q_window, self.update.q_cutoff_hz, self.dt_s)
                u_next = (q + old[len(applied):])[:n] if applied else old
            else:
                ep = (self._e_prev[c] + [0.0] * n)[:n]
                edp = (self._ed_prev[c] + [0.0] * n)[:n]
                d = self.update.delta(self._e[c], self._ed[c], ep, edp, c, self.dt_s)
                u_next = [old[i] + d[i] for i in range(n)]
            upd.append(_rms([u_next[i] - old[i] for i in range(n)]))
            new_u.append(u_next)
        err = tuple(_rms(col) for col in self._e)
        report = LearnerReport(self.iteration, n, tuple(_rms(u) for u in new_u), tuple(upd), err,
                               math.sqrt(sum(v * v for v in err)))
        if n:
            self.u = new_u
            self._e_prev, self._ed_prev = self._e, self._ed
        self._clear_trial()
        self.iteration += 1
        return report

    # -- persistence (the I/O lives in learner_io) ------------------------------------------
    def state(self) -> dict:
        """Everything needed to continue learning, as plain lists (JSON-able)."""
        return {"channels": list(self.channels), "dt_s": self.dt_s, "iteration": self.iteration,
                "u": self.u, "e_prev": self._e_prev, "ed_prev": self._ed_prev}

    def set_state(self, s: dict) -> None:
        if tuple(s["channels"]) != self.channels or float(s["dt_s"]) != self.dt_s:
            raise ValueError(f"learner memory for channels {s['channels']} at dt {s['dt_s']} s "
                             f"does not fit {list(self.channels)} at {self.dt_s} s")
        self.iteration = int(s["iteration"])
        self.u = [list(map(float, u)) for u in s["u"]]
        self._e_prev = [list(map(float, u)) for u in s["e_prev"]]
        self._ed_prev = [list(map(float, u)) for u in s["ed_prev"]]

    def save(self, path: str) -> None:
        from .learner_io import save_state
        save_state(path, self.state())

    def load(self, path: str) -> None:
        from .learner_io import load_state
        self.set_state(load_state(path))


__all__ = ["IterativeLearner", "LearnerReport", "AdaptivePdUpdate", "OnlineUpdate",
           "moving_average", "q_filter", "zero_phase_lowpass"]
