"""Quadrotor mixer: normalised thrust and torque -> motor commands, airmode off (PX4 allocator).

Source: PX4 `src/modules/control_allocator/ControlAllocation/
ControlAllocationSequentialDesaturation.cpp`, mixAirmodeDisabled() and mixYaw():
  1. mix collective, roll and pitch;
  2. desaturate along the thrust column, reducing thrust only (never raise it to unsaturate);
  3. desaturate along the roll column, then the pitch column (shrinks the differential);
  4. add yaw, desaturate along yaw with the upper bound raised by 15 % of the range
     (MINIMUM_YAW_MARGIN, so some yaw remains at full thrust), then reduce thrust only;
  5. clip to [idle, 1].
Each desaturation uses PX4's computeDesaturationGain (k_min + k_max over the saturated rotors,
rotors with |column| < 0.2 ignored) applied once and then a half step more.

Units (the torque-mode mapping, docs/onboard-control.md):
  thrust_norm in [0, 1]: fraction of the airframe's max_total_thrust_n;
  torque_norm_frd[i] in [-1, 1]: fraction of max_torque_frd_nm[i] (the torque with the rotors
  that push that axis positive at T_max and the others at 0);
  motor command u_j in [0, 1] with steady thrust T_j = u_j * T_max.
The normalised effectiveness E maps u to (roll, pitch, yaw, thrust); the mix is M = E^-1, so
without saturation the mixer is the exact inverse of the physics' allocation.

Armed idle: every rotor is held at >= idle (MOT_IDLE, default 0.05) like PX4's DSHOT_MIN /
PWM_MAIN_MINn: rotors keep spinning so torque authority returns without spin-up delay.
"""
from __future__ import annotations

from array import array
from typing import TYPE_CHECKING, NamedTuple, Sequence

from mavcore.model.allocation import invert4

if TYPE_CHECKING:
    from mavcore.model.airframe import Airframe

Vec3 = tuple[float, float, float]
Bool3 = tuple[bool, bool, bool]
MotorCommand = tuple[float, float, float, float]

_MINIMUM_YAW_MARGIN = 0.15
_WEAK_EFFECTIVENESS = 0.2
_SAT_EPS = 1e-6
_INF = float("inf")
PACK_LEN = 33


class MixerOutput(NamedTuple):
    """motor_cmd: 4 commands in [idle, 1]; saturation_positive/negative: per torque axis, the
    allocated torque fell short of the demand above/below it (PX4 unallocated_torque sign);
    torque_allocated_norm, thrust_allocated_norm: what the commands actually produce."""

    motor_cmd: MotorCommand
    saturation_positive: Bool3
    saturation_negative: Bool3
    torque_allocated_norm: Vec3
    thrust_allocated_norm: float


class Mixer:
    """Airmode-off sequential-desaturation mixer for four rotors.

    effectiveness_norm: 4x4 rows (roll, pitch, yaw, thrust) x columns (rotors): the normalised
    controls produced by unit motor command on each rotor. idle: armed minimum command.
    """

    __slots__ = ("_e", "_m", "_idle", "_cols", "_pack")

    def __init__(self, effectiveness_norm: Sequence[Sequence[float]], idle: float = 0.05) -> None:
        self._e = tuple(tuple(float(v) for v in row) for row in effectiveness_norm)
        m = invert4(self._e)  # type: ignore[arg-type]
        self._m = tuple(tuple(row) for row in m)
        # Columns of M per control axis, as tuples over rotors: roll, pitch, yaw, thrust.
        self._cols = tuple(tuple(m[j][k] for j in range(4)) for k in range(4))
        # What the C tick (_fastctl.c) reads: the columns, E row-major, idle (kept in step by
        # the idle setter, as the tick holds a view of this buffer).
        self._pack = array("d", [v for col in self._cols for v in col]
                           + [v for row in self._e for v in row] + [0.0])
        self.idle = float(idle)

    @property
    def idle(self) -> float:
        """Armed minimum motor command (MOT_IDLE), in [0, 1]."""
        return self._idle

    @idle.setter
    def idle(self, value: float) -> None:
        self._idle = value
        self._pack[PACK_LEN - 1] = value

    @classmethod
    def from_physical(cls, b_rows: Sequence[Sequence[float]], t_max_n: float,
                      max_total_thrust_n: float, max_torque_frd_nm: Vec3,
                      idle: float = 0.05) -> "Mixer":
        """Mixer from the physical effectiveness B: rotor thrusts (N) -> [T (N), tau_x, tau_y,
        tau_z (N*m)] (physics.allocation order), normalised as the torque-mode mapping says."""
        scale = (max_torque_frd_nm[0], max_torque_frd_nm[1], max_torque_frd_nm[2])
        rows = [[b_rows[k + 1][j] * t_max_n / scale[k] for j in range(4)] for k in range(3)]
        rows.append([b_rows[0][j] * t_max_n / max_total_thrust_n for j in range(4)])
        return cls(rows, idle)

    @classmethod
    def from_airframe(cls, airframe: "Airframe", idle: float = 0.05) -> "Mixer":
        """Mixer for an airframe from its physics effectiveness matrix (exact inverse)."""
        return cls.from_physical(airframe.effectiveness_matrix(), airframe.max_thrust_per_rotor_n,
                                 airframe.max_total_thrust_n, airframe.max_torque_frd_nm, idle)

    @property
    def mix_matrix(self) -> tuple[tuple[float, ...], ...]:
        """M: rows rotors, columns (roll, pitch, yaw, thrust)."""
        return self._m

    @property
    def effectiveness(self) -> tuple[tuple[float, ...], ...]:
        return self._e

    def allocated(self, u: Sequence[float]) -> tuple[float, float, float, float]:
        """(roll, pitch, yaw, thrust) normalised controls produced by motor commands u."""
        e = self._e
        return tuple(e[k][0] * u[0] + e[k][1] * u[1] + e[k][2] * u[2] + e[k][3] * u[3]
                     for k in range(4))  # type: ignore[return-value]

    def mix(self, thrust_norm: float, torque_norm_frd: Vec3) -> MixerOutput:
        """Motor commands for a collective thrust in [0, 1] and normalised torques in [-1, 1].

        Non-finite inputs are treated as 0 (a NaN must never reach a motor)."""
        t = thrust_norm if thrust_norm - thrust_norm == 0.0 else 0.0
        r, p, y = (v if v - v == 0.0 else 0.0 for v in torque_norm_frd)
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        cr, cp, cy, ct = self._cols
        lo, hi = self._idle, 1.0
        u = [ct[j] * t + cr[j] * r + cp[j] * p for j in range(4)]
        # Every desaturation gain is 0 while all rotors are inside [lo, hi]; checking that
        # first skips the passes in the common unsaturated case (same result, ~3x faster).
        if not _inside(u, lo, hi):
            _desaturate(u, ct, lo, hi, -_INF, 0.0)   # reduce thrust only
            _desaturate(u, cr, lo, hi, -_INF, _INF)
            _desaturate(u, cp, lo, hi, -_INF, _INF)
        for j in range(4):
            u[j] += cy[j] * y
        if not _inside(u, lo, hi):
            _desaturate(u, cy, lo, hi + (hi - lo) * _MINIMUM_YAW_MARGIN, -_INF, _INF)
            _desaturate(u, ct, lo, hi, -_INF, 0.0)
        cmd = tuple(lo if v < lo else (hi if v > hi else v) for v in u)
        ar, ap, ay, at = self.allocated(cmd)
        return MixerOutput(cmd,  # type: ignore[arg-type]
                           (r - ar > _SAT_EPS, p - ap > _SAT_EPS, y - ay > _SAT_EPS),
                           (r - ar < -_SAT_EPS, p - ap < -_SAT_EPS, y - ay < -_SAT_EPS),
                           (ar, ap, ay), at)


def _inside(u: Sequence[float], lo: float, hi: float) -> bool:
    return lo <= u[0] <= hi and lo <= u[1] <= hi and lo <= u[2] <= hi and lo <= u[3] <= hi


def _gain(v: Sequence[float], u: Sequence[float], lo: float, hi: float) -> float:
    """PX4 computeDesaturationGain: step along v that best brings u back into [lo, hi]."""
    k_min = 0.0
    k_max = 0.0
    for j in range(4):
        vj = v[j]
        if -_WEAK_EFFECTIVENESS < vj < _WEAK_EFFECTIVENESS:
            continue
        uj = u[j]
        if uj < lo:
            k = (lo - uj) / vj
            k_min = k if k < k_min else k_min
            k_max = k if k > k_max else k_max
        if uj > hi:
            k = (hi - uj) / vj
            k_min = k if k < k_min else k_min
            k_max = k if k > k_max else k_max
    return k_min + k_max


def _desaturate(u: list[float], v: Sequence[float], lo: float, hi: float,
                k_lo: float, k_hi: float) -> None:
    """PX4 desaturateActuators: one step plus half a corrective step, gain within [k_lo, k_hi]
    (k_hi = 0 on the thrust column means "only ever reduce thrust")."""
    k = _gain(v, u, lo, hi)
    u1 = [u[j] + k * v[j] for j in range(4)]
    k += 0.5 * _gain(v, u1, lo, hi)
    k = k_lo if k < k_lo else (k_hi if k > k_hi else k)
    for j in range(4):
        u[j] += k * v[j]
