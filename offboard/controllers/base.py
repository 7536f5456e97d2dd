"""Records and the protocols shared by every offboard control law.

Frames and units as stated once in mavcore/model/state.py: world NED (m), body FRD,
q_wxyz = (w, x, y, z) rotating FRD vectors into NED. Laws whose paper is written z-up convert in
offboard/controllers/frames.py and nowhere else.

- ``VehicleEstimate``: what the offboard node gets from ODOMETRY (velocity converted to NED).
- ``AttitudeCommand``: attitude mode (SET_ATTITUDE_TARGET): thrust (N), q_sp, yaw-rate ff.
- ``TorqueCommand``: torque mode (SET_ACTUATOR_CONTROL_TARGET group 0): thrust (N), torque (N m).
  The node normalises: thrust_norm = thrust_n / max_total_thrust_n, torque_norm_i =
  torque_frd_nm[i] / max_torque_frd_nm[i] (docs/onboard-control.md, torque mode).
- ``Controller``: name, mode, reset(), update(est, ref, dt_s) -> command; every law is one.
- ``AttitudeController``: a Controller that also flies an attitude test (update_attitude).
- ``LearningController``: a Controller with an iterative learner (begin/end_iteration, learner).
- ``PayloadController``: a Controller that carries a cable-suspended payload (seed 004).
- ``Law``: a law's registry record: name, fixed OFB_CTRL value, factory, declared capabilities.
- ``Gains``: frozen-dataclass base; ``Gains.build(**overrides)`` rejects unknown names.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Literal, NamedTuple, Protocol, Union, runtime_checkable

from mavcore.model.payload import PayloadParams, PayloadState
from mavcore.model.trajectories.attitude import AttitudeReference
from mavcore.model.trajectories.base import ReferenceSample

from .learning import IterativeLearner, LearnerReport

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
from mavcore.model.airframe import GRAVITY_M_S2 as G_M_S2  # noqa: E402 (one g, project-wide)


class VehicleEstimate(NamedTuple):
    """State estimate at t_s (s): position NED (m), velocity NED (m/s), q body FRD -> NED,
    body rates FRD (rad/s)."""

    t_s: float
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    q_wxyz: Quat
    omega_frd_rad_s: Vec3
    # The cable-suspended payload's state at t_s (seed 004; mavcore/model/payload.py), from the
    # payload's own ODOMETRY (docs/architecture.md, "The payload on the wire"); None without one.
    payload: PayloadState | None = None


class AttitudeCommand(NamedTuple):
    """Attitude mode: collective thrust (N, along body -z), attitude setpoint (FRD -> NED) and
    yaw-rate feed-forward about NED down (rad/s)."""

    thrust_n: float
    q_sp_wxyz: Quat
    yaw_rate_ff_rad_s: float


class TorqueCommand(NamedTuple):
    """Torque mode: collective thrust (N, along body -z) and body torque (N m, FRD)."""

    thrust_n: float
    torque_frd_nm: Vec3


Command = Union[AttitudeCommand, TorqueCommand]
Mode = Literal["attitude", "torque"]


@runtime_checkable
class Controller(Protocol):
    """One control law. Pure: no clock (time comes in as dt_s and est.t_s), no I/O."""

    name: str
    mode: Mode

    def reset(self) -> None:
        """Forget every integrator, filter and adaptive state (not a learner's memory)."""

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float) -> Command:
        """Command for the estimate est and reference ref; dt_s since the previous update (s)."""


@runtime_checkable
class AttitudeController(Controller, Protocol):
    """A law with an attitude-level entry point (seed 002 sec. 5): the node calls it instead of
    update() in the RUN phase of an attitude test (att_step, att_sine)."""

    def update_attitude(self, est: VehicleEstimate, att_ref: AttitudeReference,
                        dt_s: float) -> Command:
        """Command for est (trial time) tracking att_ref (Euler angles, rates, accelerations,
        rad; thrust N); dt_s since the previous update (s)."""


@runtime_checkable
class LearningController(Controller, Protocol):
    """A law with an iterative learner: its memory (learner) survives reset(); the node brackets
    every trial with begin_iteration(k) / end_iteration() and saves / loads the memory."""

    learner: IterativeLearner

    def begin_iteration(self, k: int) -> None:
        """Start trial k (0-based); the learner keeps its memory u_k."""

    def end_iteration(self) -> LearnerReport:
        """Form u_{k+1} from the trial just flown; the report says what was learned."""


@runtime_checkable
class PayloadController(Controller, Protocol):
    """A law that carries a cable-suspended payload (seed 004): the reference it tracks is the
    payload's position, and every estimate it gets has ``est.payload`` set (the node refuses to
    fly it on a vehicle without a payload on the wire). ``payload_model`` is what the law
    assumes of the payload and cable (its model knowledge, not the plant's truth)."""

    payload_model: PayloadParams


CAPABILITIES: tuple[type, ...] = (AttitudeController, LearningController, PayloadController)


@dataclasses.dataclass(frozen=True)
class Law:
    """A law's registry record, declared in its module's ``LAWS`` (offboard/controllers).

    ``ofb_ctrl`` is the law's OFB_CTRL value, fixed for good (as PX4 parameter files declare
    ``values:``): a stored campaign or a GCS of another version names the same law by it, so a
    new law takes a new number and no law's number ever changes. ``implements`` lists the
    capabilities beyond Controller that the law's objects have (AttitudeController,
    LearningController); the node asks this record, never the object."""

    name: str
    ofb_ctrl: int
    factory: Callable[..., Controller]
    implements: tuple[type, ...] = ()

    def __post_init__(self) -> None:
        if not (type(self.ofb_ctrl) is int and 0 <= self.ofb_ctrl <= 2**31 - 1):
            raise ValueError(f"law {self.name!r}: OFB_CTRL value {self.ofb_ctrl!r} is not an "
                             "INT32 >= 0")
        unknown = [c for c in self.implements if c not in CAPABILITIES]
        if unknown:
            raise ValueError(f"law {self.name!r}: {unknown} are not capabilities; known: "
                             f"{[c.__name__ for c in CAPABILITIES]}")

    @property
    def attitude(self) -> bool:
        """It flies attitude tests (AttitudeController)."""
        return AttitudeController in self.implements

    @property
    def learning(self) -> bool:
        """It has an iterative learner (LearningController)."""
        return LearningController in self.implements

    @property
    def payload(self) -> bool:
        """It carries a cable-suspended payload (PayloadController)."""
        return PayloadController in self.implements


@dataclasses.dataclass(frozen=True)
class Gains:
    """Base of every law's gains: frozen, typed, units in the field names."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, list):   # accept lists from callers, store tuples
                object.__setattr__(self, f.name, tuple(v))

    @classmethod
    def build(cls, **overrides: Any) -> "Gains":
        """Defaults overlaid with overrides; an unknown name raises TypeError naming it."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise TypeError(f"{cls.__name__}: unknown gain(s) {unknown}; known: {sorted(known)}")
        return cls(**overrides)


class ModelParams(NamedTuple):
    """What a law needs from its model of the airframe (the unscaled airframe file)."""

    mass_kg: float
    inertia_kg_m2: Vec3
    max_total_thrust_n: float
    max_torque_frd_nm: Vec3
    drag_lin_n_s_m: Vec3

    @classmethod
    def of(cls, airframe: Any) -> "ModelParams":
        """From a sitl_plant Airframe (or any object with the same attributes)."""
        return cls(float(airframe.mass_kg), tuple(airframe.inertia_kg_m2),
                   float(airframe.max_total_thrust_n), tuple(airframe.max_torque_frd_nm),
                   tuple(airframe.drag_lin_n_s_m))


def finite(v: float, fallback: float = 0.0) -> float:
    """v if finite else fallback (NaN/inf inputs never reach a command)."""
    return v if v - v == 0.0 else fallback


def clamp(v: float, lo: float, hi: float) -> float:
    """v limited to [lo, hi]; NaN maps to lo."""
    return lo if not v >= lo else (hi if v > hi else v)


def sat(x: float) -> float:
    """Boundary-layer saturation sat(x) = x for |x| <= 1, sign(x) otherwise (000 sec. 3.1)."""
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def safe_vec(v: Vec3) -> Vec3:
    return (finite(v[0]), finite(v[1]), finite(v[2]))


def estimate_is_finite(est: VehicleEstimate) -> bool:
    return all(x - x == 0.0 for x in (*est.pos_ned_m, *est.vel_ned_m_s, *est.q_wxyz,
                                      *est.omega_frd_rad_s))


def clean_estimate(est: VehicleEstimate) -> VehicleEstimate:
    """Non-finite fields replaced by 0 (quaternion by identity) so every law stays NaN-free."""
    if estimate_is_finite(est):
        return est
    q = est.q_wxyz
    if not all(x - x == 0.0 for x in q) or sum(x * x for x in q) < 1e-12:
        q = (1.0, 0.0, 0.0, 0.0)
    pl = est.payload
    if pl is not None:
        pl = PayloadState(safe_vec(pl.pos_ned_m), safe_vec(pl.vel_ned_m_s))
    return VehicleEstimate(finite(est.t_s), safe_vec(est.pos_ned_m), safe_vec(est.vel_ned_m_s),
                           q, safe_vec(est.omega_frd_rad_s), pl)


def clean_reference(ref: ReferenceSample) -> ReferenceSample:
    """Non-finite reference fields replaced by 0 (a NaN reference must not make NaN commands)."""
    total = 0.0   # fast path: a finite sum means every field is finite (NaN and inf propagate)
    for v in ref:
        total += v[0] + v[1] + v[2] if isinstance(v, tuple) else v
    if total - total == 0.0 and all(isinstance(v, (tuple, float)) for v in ref):
        return ref
    vals = []
    for v in ref:
        vals.append(safe_vec(v) if isinstance(v, tuple) else finite(float(v)))
    return type(ref)(*vals)


def dt_or(dt_s: float, default_s: float = 0.01) -> float:
    """dt clamped to [1e-4, 0.1] s; non-finite gives default_s (as the plant's modules do)."""
    if not dt_s - dt_s == 0.0:
        return default_s
    return clamp(dt_s, 1e-4, 0.1)


__all__ = ["ReferenceSample", "VehicleEstimate", "AttitudeCommand", "TorqueCommand", "Command",
           "Controller", "AttitudeController", "LearningController", "CAPABILITIES", "Law",
           "Gains", "ModelParams", "G_M_S2", "finite", "clamp", "sat", "clean_estimate",
           "clean_reference", "dt_or", "Vec3", "Quat", "Mode"]
