"""Scenario files (TOML, read with tomllib): lookup, strict validation, construction.

This is the only module of sitl_plant.environment that touches the file system.  The format is
documented in docs/scenarios.md; every unknown key, bad value or unknown channel raises
:class:`ScenarioError` naming the file, the key, what is wrong and how to fix it.
"""
from __future__ import annotations

import difflib

import math
import tomllib
from pathlib import Path

from sitl_plant.environment import processes as proc
from sitl_plant.environment.expr import Expression, ExpressionError
from sitl_plant.environment.models import (CHANNELS, FRAMES, ConstantWind, ExpressionDisturbance,
                                           FilteredWind, GaussMarkovDisturbance, LinearDrag,
                                           StepDisturbance, StepWind, zup_to_ned_frd)
from sitl_plant.environment.scenario import Fault, Mismatch, Scenario
from mavcore.model.payload import PayloadParams

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
DEFAULT_SCENARIO = "calm"
FAULT_TYPES = ("bias", "drift", "scale", "stuck")
FAULT_CHANNELS = ("roll", "pitch", "yaw", "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y",
                  "accel_z", "pos_n", "pos_e", "pos_d", "baro", "motor_1", "motor_2", "motor_3",
                  "motor_4")
_TOP = {"description", "seed", "airframe", "base_altitude_m", "as_in_paper", "notes", "signals",
        "wind", "disturbance", "mismatch", "fault", "payload"}
_PAYLOAD_KEYS = set(PayloadParams._fields) | {"reset_offset_ned_m"}


class ScenarioError(ValueError):
    """A scenario file is missing or wrong; the message names file, key, problem and fix."""


def list_scenarios() -> list[str]:
    """Names of the shipped scenarios (sitl_plant/scenarios/*.toml), sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def resolve(name_or_path: str | Path) -> Path:
    """Path of a shipped scenario name, or the given path if it names a file."""
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text or Path(text).is_file():
        path = Path(text)
        if not path.is_file():
            raise ScenarioError(f"{text}: no such scenario file")
        return path
    path = SCENARIO_DIR / f"{text}.toml"
    if not path.is_file():
        close = difflib.get_close_matches(text, list_scenarios(), n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise ScenarioError(f"unknown scenario {text!r}; {hint}shipped ones are "
                            f"{', '.join(list_scenarios())}, or give a path to a .toml file")
    return path


def load_scenario(name_or_path: str | Path = DEFAULT_SCENARIO, seed: int | None = None) -> Scenario:
    """Load a scenario by shipped name or path; ``seed`` overrides the file's seed (default 0)."""
    path = resolve(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return _Builder(path, data).build(seed)


def _channels(comp) -> set[int]:
    """The accumulator channels (CHANNELS indices) a built disturbance writes."""
    if isinstance(comp, StepDisturbance):
        return {i for i, _ in comp.nonzero}
    return {ch[0] for ch in comp.channels}


class _Builder:
    def __init__(self, path: Path, data: dict) -> None:
        self.path, self.data = path, data

    def fail(self, key: str, problem: str, fix: str) -> None:
        raise ScenarioError(f"{self.path}: {key}: {problem}. Fix: {fix}")

    # -- typed getters --------------------------------------------------------------------
    def check_keys(self, table: dict, allowed: set, where: str) -> None:
        for key in table:
            if key not in allowed:
                self.fail(f"{where}{key}", "unknown key",
                          f"use one of {', '.join(sorted(allowed))}")

    def number(self, table: dict, key: str, where: str, default=None, *, positive=False,
               nonneg=False) -> float:
        if key not in table:
            if default is None:
                self.fail(where + key, "missing", "add it (a number)")
            return default
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
            self.fail(where + key, f"{v!r} is not a number", "write a number such as 1.5")
        if positive and not v > 0:
            self.fail(where + key, f"{v!r} must be > 0", "give a positive number")
        if nonneg and not v >= 0:
            self.fail(where + key, f"{v!r} must be >= 0", "give a non-negative number")
        if not math.isfinite(v) and key != "duration_s":
            self.fail(where + key, f"{v!r} is not finite", "give a finite number")
        return float(v)

    def vec3(self, table: dict, key: str, where: str, default=None, *, scalar_ok=False,
             positive=False) -> tuple[float, float, float]:
        if key not in table and default is not None:
            return default
        v = table.get(key)
        if scalar_ok and isinstance(v, (int, float)) and not isinstance(v, bool):
            x = self.number(table, key, where, positive=positive)
            return (x, x, x)
        if not isinstance(v, list) or len(v) != 3:
            self.fail(where + key, f"{v!r} is not a list of 3 numbers",
                      "write e.g. [1.0, 0.0, 0.0]" + (" or one number" if scalar_ok else ""))
        return tuple(self.number({f"{key}[{i}]": x}, f"{key}[{i}]", where, positive=positive)
                     for i, x in enumerate(v))

    def choice(self, table: dict, key: str, where: str, options, default=None) -> str:
        v = table.get(key, default)
        if v not in options:
            self.fail(where + key, f"{v!r} is not allowed", f"use one of {', '.join(options)}")
        return v

    def expression(self, text, where: str, signal_names: tuple) -> Expression:
        if isinstance(text, (int, float)) and not isinstance(text, bool):
            text = repr(float(text))
        if not isinstance(text, str):
            self.fail(where, f"{text!r} is not an expression", 'write e.g. "0.1*D" or 2.5')
        try:
            return Expression(text, signal_names)
        except ExpressionError as exc:
            self.fail(where, str(exc), "see docs/scenarios.md, Expressions")

    # -- sections -------------------------------------------------------------------------
    def build(self, seed: int | None) -> Scenario:
        d = self.data
        self.check_keys(d, _TOP, "")
        desc = d.get("description")
        if not isinstance(desc, str) or not desc.strip():
            self.fail("description", "missing or empty", 'add description = "one line"')
        file_seed = d.get("seed", 0)
        if isinstance(file_seed, bool) or not isinstance(file_seed, int) or file_seed < 0:
            self.fail("seed", f"{file_seed!r} is not a non-negative integer", "write e.g. seed = 1")
        for key in ("airframe", "notes"):
            if key in d and not isinstance(d[key], str):
                self.fail(key, f"{d[key]!r} is not a string", f'write {key} = "..."')
        if not isinstance(d.get("as_in_paper", True), bool):
            self.fail("as_in_paper", "not a boolean", "write true or false")
        base = self.number(d, "base_altitude_m", "") if "base_altitude_m" in d else None
        self.mismatch = self.build_mismatch(d.get("mismatch", {}))
        signals = self.build_signals(d.get("signals", {}))
        names = tuple(n for n, _ in signals)
        payload, offset = self.build_payload(d["payload"]) if "payload" in d else (None, None)
        vehicle_dists, payload_dists = [], []
        for i, w in enumerate(self.array(d, "disturbance")):
            where = f"disturbance[{i}]."
            w = dict(w)
            target = self.choice(w, "target", where, ("vehicle", "payload"), default="vehicle")
            w.pop("target", None)
            comp = self.build_disturbance(w, where, names)
            if target == "vehicle":
                vehicle_dists.append(comp)
                continue
            if payload is None:
                self.fail(where + "target", '"payload" without a [payload] table',
                          "add a [payload] table (mass_kg, cable_length_m, ...) or remove target")
            if isinstance(comp, LinearDrag):
                self.fail(where + "kind", 'linear_drag cannot target the payload',
                          "give the payload's drag as [payload] drag_n_s_m")
            if _channels(comp) - {0, 1, 2}:
                self.fail(where + "target", "a torque on the payload (a point mass)",
                          "give force channels only (force_x..force_z, force_n)")
            payload_dists.append(comp)
        return Scenario(
            name=self.path.stem, description=desc.strip(),
            seed=file_seed if seed is None else seed, signals=signals,
            winds=[self.build_wind(w, f"wind[{i}].")
                   for i, w in enumerate(self.array(d, "wind"))],
            disturbances=vehicle_dists, payload_disturbances=payload_dists,
            payload=payload, payload_reset_offset_ned_m=offset or (0.0, 0.0, 0.0),
            mismatch=self.mismatch,
            faults=[self.build_fault(f, f"fault[{i}].") for i, f in enumerate(self.array(d, "fault"))],
            airframe=d.get("airframe"), base_altitude_m=base,
            as_in_paper=d.get("as_in_paper", True), source=str(self.path))

    def array(self, d: dict, key: str) -> list:
        v = d.get(key, [])
        if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
            self.fail(key, "must be an array of tables", f"write [[{key}]] sections")
        return v

    def build_signals(self, table) -> list[tuple[str, Expression]]:
        if not isinstance(table, dict):
            self.fail("signals", "must be a table", 'write [signals] then D = "..."')
        out: list[tuple[str, Expression]] = []
        for name, text in table.items():
            if not name.isidentifier() or name in ("t", "pi", "e"):
                self.fail(f"signals.{name}", "bad signal name", "use a plain identifier")
            out.append((name, self.expression(text, f"signals.{name}",
                                              tuple(n for n, _ in out))))
        return out

    def build_mismatch(self, table) -> Mismatch:
        if not isinstance(table, dict):
            self.fail("mismatch", "must be a table", "write [mismatch] then mass_scale = 1.3")
        self.check_keys(table, {"mass_scale", "inertia_scale"}, "mismatch.")
        return Mismatch(self.number(table, "mass_scale", "mismatch.", 1.0, positive=True),
                        self.vec3(table, "inertia_scale", "mismatch.", (1.0, 1.0, 1.0),
                                  scalar_ok=True, positive=True))

    def build_payload(self, table) -> tuple[PayloadParams, tuple[float, float, float]]:
        """[payload]: seed 004's cable-suspended payload (keys = PayloadParams' fields, default
        PayloadParams' values, and reset_offset_ned_m)."""
        if not isinstance(table, dict):
            self.fail("payload", "must be a table", "write [payload] then mass_kg = 0.6")
        self.check_keys(table, _PAYLOAD_KEYS, "payload.")
        w, dflt = "payload.", PayloadParams()
        params = PayloadParams(
            mass_kg=self.number(table, "mass_kg", w, dflt.mass_kg, positive=True),
            cable_length_m=self.number(table, "cable_length_m", w, dflt.cable_length_m,
                                       positive=True),
            attach_frd_m=self.vec3(table, "attach_frd_m", w, tuple(dflt.attach_frd_m)),
            drag_n_s_m=self.number(table, "drag_n_s_m", w, dflt.drag_n_s_m, nonneg=True),
            cable_stiffness_n_m=self.number(table, "cable_stiffness_n_m", w,
                                            dflt.cable_stiffness_n_m, positive=True),
            cable_damping_n_s_m=self.number(table, "cable_damping_n_s_m", w,
                                            dflt.cable_damping_n_s_m, nonneg=True))
        return params, self.vec3(table, "reset_offset_ned_m", w, (0.0, 0.0, 0.0))

    def build_fault(self, t: dict, where: str) -> Fault:
        self.check_keys(t, {"time_s", "channel", "type", "value", "unit", "duration_s"}, where)
        unit = t.get("unit")
        if not isinstance(unit, str) or not unit:
            self.fail(where + "unit", "missing", 'write unit = "rad" (the unit of value)')
        return Fault(self.number(t, "time_s", where, nonneg=True),
                     self.choice(t, "channel", where, FAULT_CHANNELS),
                     self.choice(t, "type", where, FAULT_TYPES),
                     self.number(t, "value", where), unit,
                     self.number(t, "duration_s", where, math.inf, positive=True))

    def build_wind(self, t: dict, where: str):
        kind = self.choice(t, "kind", where, ("constant", "step_gust", "gauss_markov", "dryden"))
        if kind == "constant":
            self.check_keys(t, {"kind", "ned_m_s"}, where)
            return ConstantWind(self.vec3(t, "ned_m_s", where))
        if kind == "step_gust":
            self.check_keys(t, {"kind", "start_s", "duration_s", "ned_m_s"}, where)
            return StepWind(self.number(t, "start_s", where, nonneg=True),
                            self.number(t, "duration_s", where, math.inf, positive=True),
                            self.vec3(t, "ned_m_s", where))
        if kind == "gauss_markov":
            self.check_keys(t, {"kind", "sigma_m_s", "tau_s"}, where)
            sig = self.vec3(t, "sigma_m_s", where, scalar_ok=True)
            tau = self.vec3(t, "tau_s", where, scalar_ok=True, positive=True)
            if min(sig) < 0:
                self.fail(where + "sigma_m_s", "negative", "give standard deviations >= 0")
            return FilteredWind([proc.gauss_markov(s, k) for s, k in zip(sig, tau)])
        return self.build_dryden(t, where)

    def build_dryden(self, t: dict, where: str) -> FilteredWind:
        self.check_keys(t, {"kind", "airspeed_m_s", "heading_deg", "altitude_m", "intensity",
                            "w20_m_s", "length_scales_m", "sigmas_m_s"}, where)
        v = self.number(t, "airspeed_m_s", where, positive=True)
        heading = math.radians(self.number(t, "heading_deg", where, 0.0))
        if "length_scales_m" in t or "sigmas_m_s" in t:
            for key in ("altitude_m", "intensity", "w20_m_s"):
                if key in t:
                    self.fail(where + key, "given together with length_scales_m/sigmas_m_s",
                              "give either altitude_m + intensity (or w20_m_s), or both "
                              "length_scales_m and sigmas_m_s")
            lengths = self.vec3(t, "length_scales_m", where, positive=True)
            sigmas = self.vec3(t, "sigmas_m_s", where)
        else:
            h = self.number(t, "altitude_m", where)
            if not 10 * proc.FT_M <= h <= 1000 * proc.FT_M:
                self.fail(where + "altitude_m", f"{h} m is outside the MIL-F-8785C low-altitude "
                          "range 3.048..304.8 m", "give length_scales_m and sigmas_m_s instead")
            if "w20_m_s" in t and "intensity" in t:
                self.fail(where + "w20_m_s", "given together with intensity", "give one of them")
            w20 = (self.number(t, "w20_m_s", where, nonneg=True) if "w20_m_s" in t else
                   proc.W20_KT[self.choice(t, "intensity", where, tuple(proc.W20_KT))]
                   * proc.KT_M_S)
            lengths, sigmas = proc.dryden_low_altitude(h, w20)
        if min(sigmas) < 0:
            self.fail(where + "sigmas_m_s", "negative", "give intensities >= 0")
        filters = [proc.dryden_u(sigmas[0], lengths[0], v),
                   proc.dryden_vw(sigmas[1], lengths[1], v),
                   proc.dryden_vw(sigmas[2], lengths[2], v)]
        return FilteredWind(filters, heading)

    def build_disturbance(self, t: dict, where: str, signal_names: tuple):
        kind = self.choice(t, "kind", where, ("expression", "step", "gauss_markov", "linear_drag"),
                           default="expression")
        if kind == "linear_drag":
            self.check_keys(t, {"kind", "force_n_per_m_s", "torque_nm_per_rad_s"}, where)
            return LinearDrag(self.vec3(t, "force_n_per_m_s", where, (0.0,) * 3, scalar_ok=True),
                              self.vec3(t, "torque_nm_per_rad_s", where, (0.0,) * 3,
                                        scalar_ok=True))
        frame = self.choice(t, "frame", where, FRAMES, default="ned")
        sign = t.get("sign", 1)
        if sign not in (1, -1) or isinstance(sign, bool):
            self.fail(where + "sign", f"{sign!r} is not 1 or -1",
                      "use -1 where the paper writes the disturbance as -d/m")
        if kind == "step":
            self.check_keys(t, {"kind", "frame", "sign", "start_s", "duration_s", "force_n",
                                "torque_nm"}, where)
            if "force_n" not in t and "torque_nm" not in t:
                self.fail(where + "force_n", "neither force_n nor torque_nm given", "give one")
            raw = (self.vec3(t, "force_n", where, (0.0,) * 3)
                   + self.vec3(t, "torque_nm", where, (0.0,) * 3))
            return StepDisturbance(self.number(t, "start_s", where, nonneg=True),
                                   self.number(t, "duration_s", where, math.inf, positive=True),
                                   [sign * zup_to_ned_frd(frame, i) * v for i, v in enumerate(raw)])
        if kind == "gauss_markov":
            self.check_keys(t, {"kind", "frame", "sign", "sigma", "tau_s"}, where)
            sig, tau = self.per_channel(t, "sigma", where), self.per_channel(t, "tau_s", where)
            chans = []
            for ch, s in sig.items():
                if ch not in tau:
                    self.fail(where + "tau_s", f"no correlation time for {ch}",
                              f"add {ch} to tau_s or give tau_s as one number")
                if s < 0 or tau[ch] <= 0:
                    self.fail(where + ch, "sigma must be >= 0 and tau_s > 0", "fix the values")
                i = CHANNELS.index(ch)
                chans.append((i, sign * zup_to_ned_frd(frame, i), proc.gauss_markov(s, tau[ch])))
            return GaussMarkovDisturbance(chans)
        return self.build_expression(t, where, signal_names, frame, sign)

    def per_channel(self, t: dict, key: str, where: str) -> dict[str, float]:
        v = t.get(key)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return {ch: float(v) for ch in CHANNELS}
        if not isinstance(v, dict) or not v:
            self.fail(where + key, "missing or not a table", f"write {key} = {{ force_x = 0.3 }}")
        self.check_keys(v, set(CHANNELS), f"{where}{key}.")
        return {ch: self.number(v, ch, f"{where}{key}.") for ch in v}

    def build_expression(self, t: dict, where: str, signal_names: tuple, frame: str,
                         sign: int) -> ExpressionDisturbance:
        self.check_keys(t, {"kind", "frame", "sign", "units", "mass_kg", "inertia_kg_m2",
                            *CHANNELS}, where)
        units = self.choice(t, "units", where, ("force", "acceleration"), default="force")
        scale = [1.0] * 6
        if units == "acceleration":
            # Acceleration disturbances (seed 003 case 2) must give the paper's acceleration on
            # the *true* plant, so the true (mismatched) mass and inertia convert them.
            m = self.number(t, "mass_kg", where, positive=True) * self.mismatch.mass_scale
            inertia = self.vec3(t, "inertia_kg_m2", where, positive=True)
            scale = [m, m, m] + [i * s for i, s in zip(inertia, self.mismatch.inertia_scale)]
        elif "mass_kg" in t or "inertia_kg_m2" in t:
            self.fail(where + "mass_kg", 'only used with units = "acceleration"',
                      'remove it or set units = "acceleration"')
        chans = [(i, sign * zup_to_ned_frd(frame, i) * scale[i],
                  self.expression(t[ch], where + ch, signal_names))
                 for i, ch in enumerate(CHANNELS) if ch in t]
        if not chans:
            self.fail(where + "force_x", "no channel given",
                      f"give at least one of {', '.join(CHANNELS)}")
        return ExpressionDisturbance(chans)
