"""Parameters of the offboard computer (compid 191), declared once and served over PARAM_*.

Three groups, all in one table (docs/protocol.md lists them):

- the node's own: OFB_CTRL (the law, by the fixed value each law declares in its module's
  ``LAWS``: offboard/controllers), OFB_RATE_HZ, ...;
- the trajectory to fly: TRJ_KIND (index into the kinds) and one parameter per field of every
  kind's parameter dataclass, named ``<KIND>_<FIELD>`` (e.g. LEM_RATE, CIR_RADIUS);
- every law's gains: one parameter per field of its gains dataclass, ``<LAW>_<FIELD>``.

The kind and law tables are generated from the dataclasses themselves (their defaults, and
their declared lower bounds where the trajectory library gives them), so nothing is declared
twice; names are at most 16 characters and unique, which the module asserts at import.
"""
from __future__ import annotations

import dataclasses
import math
import re
from typing import Any, Mapping

from offboard.controllers import CONTROLLERS, REGISTRY, Gains, law_of_ofb_ctrl
from mavcore.model.trajectories import KINDS, make_trajectory
from mavcore.params.definitions import ParamDef

LAW_NAMES: tuple[str, ...] = tuple(sorted(CONTROLLERS))
# name -> OFB_CTRL value, as each law declares it (never a position in a list: offboard/controllers)
LAW_VALUES: dict[str, int] = {n: REGISTRY[n].ofb_ctrl for n in LAW_NAMES}
DEFAULT_LAW = "smc"
KIND_NAMES: tuple[str, ...] = tuple(KINDS)
BIG = 1e6

_KIND_PREFIX = {"lemniscate": "LEM", "helix": "HLX", "square": "SQR", "quintic": "QNT",
                "circle": "CIR", "hover": "HOV", "att_step": "AST", "att_sine": "ASN"}
_UNIT_SUFFIX = re.compile(r"_(1_s2|1_s|m_s2|m_s|rad_s2|rad_s|rad|deg|m|s|n|nm|hz|kg)$")
_UNITS = {"1_s2": "1/s^2", "1_s": "1/s", "m_s2": "m/s^2", "m_s": "m/s", "rad_s2": "rad/s^2",
          "rad_s": "rad/s", "nm": "N*m", "n": "N", "hz": "Hz"}


def _unit(field: str) -> str:
    m = _UNIT_SUFFIX.search(field)
    return "" if m is None else _UNITS.get(m.group(1), m.group(1))

NODE_PARAMS: tuple[ParamDef, ...] = (
    ParamDef("OFB_CTRL", "INT32", LAW_VALUES[DEFAULT_LAW], min(LAW_VALUES.values()),
             max(LAW_VALUES.values()), "", "control law: " + ", ".join(
                 f"{v} {n}" for v, n in sorted((v, n) for n, v in LAW_VALUES.items()))),
    ParamDef("OFB_RATE_HZ", "REAL32", 100.0, 10.0, 500.0, "Hz", "control rate (lockstep "
             "period = 1/rate)"),
    ParamDef("OFB_SETTLE_TOL", "REAL32", 0.1, 0.01, 10.0, "m", "settling tolerance of the "
             "metrics and of the fly-back approach"),
    ParamDef("OFB_EBOUND", "REAL32", 0.0, 0.0, 100.0, "m", "error bound counted as a "
             "constraint violation (0: off)"),
    ParamDef("OFB_APPR_SPD", "REAL32", 1.0, 0.1, 10.0, "m/s", "fly-back speed to the start"),
    ParamDef("OFB_APPR_TO", "REAL32", 30.0, 1.0, 600.0, "s", "fly-back timeout (sim time)"),
    ParamDef("TRJ_KIND", "INT32", 0, 0, len(KIND_NAMES) - 1, "", "trajectory: " + ", ".join(
        f"{i} {n}" for i, n in enumerate(KIND_NAMES))),
)


def _short(field: str) -> str:
    base = _UNIT_SUFFIX.sub("", field)
    return (base.upper().replace("LAMBDA", "LAM").replace("_ZUP", "")
            .replace("AMPLITUDE", "AMP").replace("BASE_ALTITUDE", "BASE_ALT"))


_LAW_PREFIX = {"baseline_pid": "PID", "baseline_se3": "SE3", "se3_torque": "SE3T",
               "smc": "SMC", "smc_torque": "SMCT", "sm_ailc": "AILC", "sm_ailc_torque": "AILT",
               "pd_ilc": "PDI", "spd_ilc": "SPDI", "ab_position": "ABP",
               "ftc_004": "FTC", "ftc_004_att": "FTCA", "ftc_ilc_004": "FTCI",
               "bsmc_004": "BSM", "bsmc_004_att": "BSMA"}


def _law_prefix(name: str) -> str:
    """Short, stable prefix of a law's gain parameters (a table; new laws get one derived)."""
    return _LAW_PREFIX.get(name) or name.replace("_", "")[:4].upper()


class Slot:
    """One generated parameter: where its value goes (a kind's or a law's field)."""

    def __init__(self, pdef: ParamDef, owner: str, field: str, choices=None, index=None):
        self.pdef, self.owner, self.field, self.choices, self.index = pdef, owner, field, \
            choices, index


def _kind_slots() -> list[Slot]:
    out = []
    for kind in KIND_NAMES:
        resolved = make_trajectory(kind).params
        for f in dataclasses.fields(resolved):
            name = f"{_KIND_PREFIX.get(kind, kind[:3].upper())}_{_short(f.name)}"[:16]
            value = getattr(resolved, f.name)
            choices = f.metadata.get("choices")
            doc = f"{kind}: {f.metadata.get('doc', f.name)}"[:120]
            if choices:
                out.append(Slot(ParamDef(name, "INT32", choices.index(value), 0,
                                         len(choices) - 1, "", doc + " (" + ", ".join(
                                             f"{i} {c}" for i, c in enumerate(choices)) + ")"),
                                kind, f.name, choices))
            else:
                low = f.metadata.get("low")
                out.append(Slot(ParamDef(name, "REAL32", float(value),
                                         -BIG if low is None else float(low), BIG,
                                         _unit(f.name), doc),
                                kind, f.name))
    return out


def _law_slots() -> list[Slot]:
    """Each law's gains as built by its factory (laws keep their gains record in .gains)."""
    from mavcore.model.airframe import load_airframe
    model = load_airframe("x500")
    out = []
    for law in LAW_NAMES:
        ctrl = CONTROLLERS[law](model)
        records = [v for v in vars(ctrl).values() if isinstance(v, Gains)]  # e.g. SMC + ILC
        for gains, f in ((g, f) for g in records for f in dataclasses.fields(g)):
            default = getattr(gains, f.name)
            values = default if isinstance(default, tuple) else (default,)
            if any(isinstance(v, str) for v in values):
                continue   # choice-valued gains (e.g. an Euler convention) stay at their default
            for i, v in enumerate(values):
                suffix = "" if len(values) == 1 else "XYZ"[i] if len(values) == 3 else str(i)
                name = f"{_law_prefix(law)}_{_short(f.name)}{suffix}"[:16]
                if isinstance(v, bool):
                    pdef = ParamDef.flag(name, v, f"{law}: {f.name} (0/1)")
                elif isinstance(v, int):
                    pdef = ParamDef(name, "INT32", v, -BIG, BIG, "", f"{law}: {f.name}")
                else:
                    lo = 0.0 if v >= 0 else -BIG
                    pdef = ParamDef(name, "REAL32", float(v), lo, BIG, _unit(f.name),
                                    f"{law}: {f.name}")
                out.append(Slot(pdef, law, f.name, index=None if len(values) == 1 else i))
    return out


KIND_SLOTS = _kind_slots()
LAW_SLOTS = _law_slots()
OFFBOARD_PARAMS: tuple[ParamDef, ...] = NODE_PARAMS + tuple(
    s.pdef for s in KIND_SLOTS + LAW_SLOTS)
_names = [p.name for p in OFFBOARD_PARAMS]
assert len(_names) == len(set(_names)), sorted(n for n in _names if _names.count(n) > 1)


def trajectory_overrides(values: Mapping[str, float]) -> tuple[str, dict[str, Any]]:
    """(kind, {field: value}) selected by TRJ_KIND and its parameters."""
    kind = KIND_NAMES[int(values["TRJ_KIND"])]
    fields = {}
    for s in KIND_SLOTS:
        if s.owner == kind:
            v = values[s.pdef.name]
            fields[s.field] = s.choices[int(v)] if s.choices else float(v)
    return kind, fields


def trajectory_values(kind: str, params: Any) -> dict[str, float]:
    """Parameter values that select kind with the given params (the GCS sends these)."""
    out = {"TRJ_KIND": float(KIND_NAMES.index(kind))}
    for s in KIND_SLOTS:
        if s.owner == kind:
            v = getattr(params, s.field)
            out[s.pdef.name] = float(s.choices.index(v)) if s.choices else float(v)
    return out


def law_name(ofb_ctrl: float) -> str:
    """The law selected by an OFB_CTRL value (a value no law declares -> ValueError)."""
    return law_of_ofb_ctrl(int(ofb_ctrl)).name


def law_gains(law: str, values: Mapping[str, float]) -> dict[str, Any]:
    """Gain overrides of law from the parameter values (tuples reassembled)."""
    gains: dict[str, Any] = {}
    for s in LAW_SLOTS:
        if s.owner != law:
            continue
        v = values[s.pdef.name]
        v = bool(v) if s.pdef.boolean else int(v) if s.pdef.type == "INT32" else float(v)
        if s.index is None:
            gains[s.field] = v
        else:
            gains.setdefault(s.field, []).append(v)
    return {k: tuple(v) if isinstance(v, list) else v for k, v in gains.items()}


def law_param_names(law: str) -> dict[str, str]:
    """field -> parameter name(s) of a law's gains, for --set on the command line."""
    out: dict[str, str] = {}
    for s in LAW_SLOTS:
        if s.owner == law:
            out.setdefault(s.field, s.pdef.name)
    return out


def finite(v: float) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)
