"""Airframe records: physical constants of one quadrotor, read from mavcore/model/airframes/*.toml.

Each file holds one flat table of the keys below (units in the names), an optional `[params]`
table of PX4 parameter overrides (name -> number, applied by the firmware) and a `[notes]` table
(key -> text) that says, per key, whether the value is from the paper (with table reference) or
chosen, and why.  Values are validated on construction: a misspelt or missing key, a non-physical
value or an airframe that cannot hover within its motor limits raises AirframeError naming the
file, the key and the fix.

Model conventions used by sitl_plant.physics.dynamics:
- rotor thrust T_i = k_thrust_n_s2 * omega_i^2 (N), drag torque Q_i = k_torque_nm_s2 * omega_i^2;
- drag_lin_n_s_m: linear drag per *world NED* axis on the air-relative velocity (N per m/s), as in
  seed 002's model (x'' = ... - k_x x'/m) and seed 003 eq. (7) (F_d = diag(k_dx, k_dy, k_dz) xi');
  NED rather than body axes so that horizontal and vertical drag can differ regardless of tilt;
- drag_rot_nm_s_rad: linear rotational drag per *body FRD* axis (N*m per rad/s), seed 002 Table 1
  (k_phi, k_theta, k_psi) and seed 003 eq. (10);
- rotor_inertia_kg_m2: J_r of one rotor (gyroscopic term, seed 001 eq. (1), seed 003 eq. (11)).

Only load_airframe() and list_airframes() touch the file system; Airframe itself is pure data.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from . import allocation
from .allocation import Geometry, Matrix4, RotorSpec

GRAVITY_M_S2 = 9.80665
AIRFRAME_DIR = Path(__file__).resolve().parent / "airframes"
# Principal moments of a rigid body obey I_a + I_b >= I_c.  Flat quadrotors sit on that limit
# (seed 003 Table 1 is 0.03 % below it); the tolerance absorbs such rounding, not real errors.
_INERTIA_TRIANGLE_TOL = 0.01


class AirframeError(ValueError):
    """An airframe file or record is missing a value or holds an inconsistent one."""


@dataclass(frozen=True)
class Airframe:
    """One quadrotor's physical constants (SI units as named; see the module docstring)."""

    name: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]        # (Ixx, Iyy, Izz) about body FRD axes
    arm_length_m: float                               # centre of mass to rotor hub
    geometry: Geometry                                # '+' or 'x', motor order in allocation.py
    k_thrust_n_s2: float                              # T = k_thrust * omega^2
    k_torque_nm_s2: float                             # Q = k_torque * omega^2
    rotor_inertia_kg_m2: float                        # J_r of one rotor about its axis
    motor_tau_s: float                                # first-order rotor speed time constant
    rotor_min_rad_s: float                            # idle speed while commanded u > 0
    rotor_max_rad_s: float
    drag_lin_n_s_m: tuple[float, float, float]        # per NED axis, on air-relative velocity
    drag_rot_nm_s_rad: tuple[float, float, float]     # per FRD axis
    params: dict[str, float] = field(default_factory=dict)   # PX4 parameter overrides
    source: str = ""                                  # document and tables the values come from
    notes: dict[str, str] = field(default_factory=dict, compare=False)
    path: str = field(default="<direct>", compare=False)

    def __post_init__(self) -> None:
        for key in _VEC3:   # accept lists from callers; the record itself stays immutable
            if isinstance(getattr(self, key), list):
                object.__setattr__(self, key, tuple(getattr(self, key)))
        _validate(self)

    # -- derived quantities ---------------------------------------------------------------
    @property
    def weight_n(self) -> float:
        """m g (N), g = 9.80665 m/s^2."""
        return self.mass_kg * GRAVITY_M_S2

    @property
    def max_thrust_per_rotor_n(self) -> float:
        """k_thrust * omega_max^2 (N)."""
        return self.k_thrust_n_s2 * self.rotor_max_rad_s ** 2

    @property
    def max_total_thrust_n(self) -> float:
        """Four rotors at omega_max (N)."""
        return 4.0 * self.max_thrust_per_rotor_n

    @property
    def thrust_to_weight(self) -> float:
        """max_total_thrust_n / weight_n."""
        return self.max_total_thrust_n / self.weight_n

    @property
    def hover_throttle(self) -> float:
        """Normalised motor command u (same on all rotors) whose steady thrust equals m g."""
        return self.weight_n / self.max_total_thrust_n

    @property
    def hover_rotor_rad_s(self) -> float:
        """Rotor speed (rad/s) at hover: sqrt(m g / (4 k_thrust))."""
        return math.sqrt(self.weight_n / (4.0 * self.k_thrust_n_s2))

    @property
    def torque_per_thrust_m(self) -> float:
        """k_torque / k_thrust (m): yaw drag torque per newton of rotor thrust."""
        return self.k_torque_nm_s2 / self.k_thrust_n_s2

    @property
    def rotors(self) -> tuple[RotorSpec, ...]:
        """Rotor positions (FRD) and spins in motor order."""
        return allocation.rotor_layout(self.geometry, self.arm_length_m)

    def effectiveness_matrix(self) -> Matrix4:
        """E: [T N, tau_x, tau_y, tau_z N*m FRD] = E @ rotor thrusts (N)."""
        return allocation.effectiveness_matrix(self.geometry, self.arm_length_m,
                                               self.torque_per_thrust_m)

    def allocation_matrix(self) -> Matrix4:
        """E^-1: rotor thrusts (N) for a wrench [T N, tau_x, tau_y, tau_z N*m FRD]."""
        return allocation.invert4(self.effectiveness_matrix())

    @property
    def max_torque_frd_nm(self) -> tuple[float, float, float]:
        """Per-axis torque (N*m FRD) with the positively contributing rotors at T_max, others 0.

        This is the unit of normalised torque used by the mixer and the torque mode.
        """
        e = self.effectiveness_matrix()
        t_max = self.max_thrust_per_rotor_n
        return tuple(sum(v for v in e[row] if v > 0.0) * t_max
                     for row in (1, 2, 3))                             # type: ignore[return-value]


# -- validation ---------------------------------------------------------------------------------
_FIELDS = tuple(f.name for f in dataclasses.fields(Airframe))
_REQUIRED = tuple(f.name for f in dataclasses.fields(Airframe)
                  if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)
_FILE_KEYS = tuple(k for k in _FIELDS if k != "path")
_VEC3 = ("inertia_kg_m2", "drag_lin_n_s_m", "drag_rot_nm_s_rad")


def _fail(origin: str, key: str, problem: str, fix: str) -> AirframeError:
    return AirframeError(f"{origin}: key '{key}': {problem}; fix: {fix}")


def _check_number(origin: str, key: str, v: Any) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _fail(origin, key, f"{v!r} is not a finite number", f"set {key} to a number")


def _validate(a: Airframe) -> None:
    o = a.path
    for key in ("mass_kg", "arm_length_m", "k_thrust_n_s2", "k_torque_nm_s2",
                "rotor_inertia_kg_m2", "motor_tau_s", "rotor_min_rad_s", "rotor_max_rad_s"):
        _check_number(o, key, getattr(a, key))
    for key in _VEC3:
        v = getattr(a, key)
        if not isinstance(v, tuple) or len(v) != 3:
            raise _fail(o, key, f"{v!r} is not a list of 3 numbers", f"write {key} = [x, y, z]")
        for c in v:
            _check_number(o, key, c)
        if min(v) < 0.0 or (key == "inertia_kg_m2" and min(v) <= 0.0):
            raise _fail(o, key, f"{v!r} has a negative or zero component",
                        "use positive values (drag may be 0)")
    for key in ("mass_kg", "arm_length_m", "k_thrust_n_s2", "k_torque_nm_s2", "motor_tau_s",
                "rotor_max_rad_s"):
        if getattr(a, key) <= 0.0:
            raise _fail(o, key, f"{getattr(a, key)!r} must be > 0", f"give a positive {key}")
    for key in ("rotor_inertia_kg_m2", "rotor_min_rad_s"):
        if getattr(a, key) < 0.0:
            raise _fail(o, key, f"{getattr(a, key)!r} must be >= 0", f"give {key} >= 0")
    if a.geometry not in allocation.GEOMETRIES:
        raise _fail(o, "geometry", f"{a.geometry!r} is not a known geometry",
                    "use geometry = \"+\" or \"x\"")
    if a.rotor_min_rad_s >= a.rotor_max_rad_s:
        raise _fail(o, "rotor_min_rad_s", f"{a.rotor_min_rad_s} >= rotor_max_rad_s "
                    f"{a.rotor_max_rad_s}", "make rotor_min_rad_s < rotor_max_rad_s")
    ixx, iyy, izz = a.inertia_kg_m2
    for i, j, k, axis in ((ixx, iyy, izz, "z"), (iyy, izz, ixx, "x"), (izz, ixx, iyy, "y")):
        if i + j < k * (1.0 - _INERTIA_TRIANGLE_TOL):
            raise _fail(o, "inertia_kg_m2", f"I_{axis} exceeds the sum of the other two "
                        "(no rigid body has that)", "check the inertia values and their order")
    if a.weight_n > a.max_total_thrust_n:
        need = math.sqrt(a.weight_n / (4.0 * a.k_thrust_n_s2))
        raise _fail(o, "rotor_max_rad_s", f"hover impossible: max thrust "
                    f"{a.max_total_thrust_n:.3g} N < weight {a.weight_n:.3g} N",
                    f"raise rotor_max_rad_s above {need:.4g} (or k_thrust_n_s2, or lower mass)")
    if 4.0 * a.k_thrust_n_s2 * a.rotor_min_rad_s ** 2 > a.weight_n:
        raise _fail(o, "rotor_min_rad_s", "idle thrust exceeds the weight: it cannot descend",
                    f"lower rotor_min_rad_s below {a.hover_rotor_rad_s:.4g}")
    for pname, pval in a.params.items():
        if not isinstance(pname, str) or not 0 < len(pname) <= 16:
            raise _fail(o, f"params.{pname}", "PX4 parameter names are 1-16 characters",
                        "use the PX4 parameter name")
        _check_number(o, f"params.{pname}", pval)
    for nkey, text in a.notes.items():
        if not isinstance(text, str):
            raise _fail(o, f"notes.{nkey}", "notes are text", "quote the note")


# -- loading ----------------------------------------------------------------------------------
def airframe_from_mapping(data: Mapping[str, Any], origin: str = "<mapping>") -> Airframe:
    """Build an Airframe from a parsed TOML table (origin names the file in error messages)."""
    for key in data:
        if key not in _FILE_KEYS:
            close = difflib.get_close_matches(key, _FILE_KEYS, n=1)
            fix = f"did you mean '{close[0]}'?" if close else f"valid keys: {', '.join(_FILE_KEYS)}"
            raise _fail(origin, key, "unknown key", fix)
    for key in _REQUIRED:
        if key not in data:
            raise _fail(origin, key, "missing", f"add {key} = <value> (unit in the name)")
    kwargs = dict(data)
    for key in ("params", "notes"):
        if key in kwargs and not isinstance(kwargs[key], dict):
            raise _fail(origin, key, "must be a table", f"write [{key}] followed by key = value")
        kwargs[key] = dict(kwargs.get(key, {}))
    for key in ("name", "source", "geometry"):
        if key in kwargs and not isinstance(kwargs[key], str):
            raise _fail(origin, key, f"{kwargs[key]!r} is not a string", f"quote {key}")
    return Airframe(path=origin, **kwargs)


def list_airframes() -> tuple[str, ...]:
    """Names of the airframe files shipped in mavcore/model/airframes/, sorted."""
    return tuple(sorted(p.stem for p in AIRFRAME_DIR.glob("*.toml")))


def load_airframe(name_or_path: str | Path) -> Airframe:
    """Load a shipped airframe by name ('x500', 'seed001', ...) or any TOML file by path."""
    text = str(name_or_path)
    path = Path(text)
    if not (text.endswith(".toml") or path.exists()):
        path = AIRFRAME_DIR / f"{text}.toml"
        if not path.exists():
            raise AirframeError(f"{text}: no such airframe; fix: use one of "
                                f"{', '.join(list_airframes())} or a path to a .toml file")
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise AirframeError(f"{path}: cannot read: {exc}; fix: check the path") from exc
    except tomllib.TOMLDecodeError as exc:
        raise AirframeError(f"{path}: invalid TOML: {exc}; fix: correct the syntax") from exc
    return airframe_from_mapping(data, str(path))
