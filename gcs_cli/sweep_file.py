"""Study files (`gcs sweep FILE.toml`, docs/sweeps.md): the base campaign, the varied dimensions,
and the points they give.

A study is read and checked whole before anything starts: every error is one UsageError line
naming the key (``grid.gain.AILC_MUU: unknown offboard parameter ...``). The points are a pure
function of the file: the grid's cartesian product (in the file's order) crossed with the
random draws, which are drawn once from the study's seed (numpy's default generator), so every
grid point sees the same draws (paired comparisons: the same 200 mass/inertia draws for each law)
and the numbers do not depend on how many workers fly them or in which order they finish.

Dimensions (the same names in [base], [grid] and [random]):

    controller, airframe, scenario, traj, iterations   the campaign's own options
    gain.<PARAM>       an offboard gain parameter (`offboard --list-params`)
    set.<key>          a trajectory parameter (`gcs plan KIND --help`)
    seed               the scenario's seed (wind, noise: the plant's --seed)
    mismatch.mass_scale, mismatch.inertia_scale   the plant's true mass / inertia over the
                       controllers' model (replaces the scenario's [mismatch])
    disturbance_scale  every expression disturbance channel of the scenario times this
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable

from gcs_cli.args import FilesError, UsageError

CAMPAIGN_KEYS = ("controller", "airframe", "scenario", "traj", "iterations")
SCENARIO_KEYS = ("seed", "mismatch.mass_scale", "mismatch.inertia_scale", "disturbance_scale")
BASE_ONLY = ("reset", "rate_hz", "fly_infeasible")
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"),
                 "loguniform": ("low", "high")}
TOP_KEYS = ("study", "base", "grid", "random")
STUDY_KEYS = ("id", "description", "seed", "samples", "tlogs", "metric")
MAX_POINTS = 100_000


@dataclass(frozen=True)
class Point:
    """One campaign of a study: its index and the values of the varied dimensions."""

    index: int
    params: dict[str, Any]

    def label(self) -> str:
        return ", ".join(f"{k}={_fmt(v)}" for k, v in self.params.items())


@dataclass
class Study:
    """A checked study file: what is flown at every point."""

    id: str
    description: str
    base: dict[str, Any]          # dimension name -> value (flattened: "gain.AILC_MU")
    grid: dict[str, list]         # dimension -> values, in the file's order
    random: dict[str, dict]       # dimension -> {"dist": ..., parameters}
    seed: int = 0
    samples: int = 0              # random draws (0: no [random])
    tlogs: bool = False
    metric: str = "RMSE_POS"
    points: list[Point] = field(default_factory=list)

    def definition(self) -> dict:
        """What the study is, as stored (the id and the description aside)."""
        return {"base": self.base, "grid": self.grid, "random": self.random, "seed": self.seed,
                "samples": self.samples}

    def digest(self) -> str:
        """A short hash of the definition: a rerun of the same id must fly the same points."""
        text = json.dumps(self.definition(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def spec(self, point: Point):
        """The campaign (CampaignSpec) of a point, without the scenario derivation."""
        return point_spec({**self.base, **point.params}, self.id, point.index)


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _flatten(table: dict, where: str, prefix: str = "") -> dict[str, Any]:
    """{"gain": {"AILC_MU": [..]}} -> {"gain.AILC_MU": [..]}; a random dimension's own table
    ({"dist": ...}) is a leaf."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and key in ("gain", "gains", "set", "mismatch") and not prefix:
            name = {"gains": "gain"}.get(key, key)
            out.update(_flatten(value, where, name + "."))
        else:
            out[name] = value
    return out


def _check_dimension(name: str, where: str) -> None:
    from offboard import params as P
    from mavcore.model.trajectories.fields import did_you_mean
    known = (*CAMPAIGN_KEYS, *SCENARIO_KEYS)
    if name in known:
        return
    head, dot, tail = name.partition(".")
    if head == "gain" and dot:
        names = {p.name for p in P.OFFBOARD_PARAMS}
        if tail not in names:
            raise UsageError(f"{where}.{name}: unknown offboard parameter {tail!r}"
                             f"{did_you_mean(tail, sorted(names))}; fix: see `offboard "
                             "--list-params`")
        return
    if head == "set" and dot:
        return   # checked with the trajectory kind, in point_spec
    raise UsageError(f"{where}.{name}: unknown dimension{did_you_mean(name, list(known))}; fix: "
                     f"use one of {', '.join(known)}, gain.<PARAM> or set.<key> "
                     "(docs/sweeps.md)")


def _values(name: str, raw: Any, where: str) -> list:
    """A grid dimension's values: a list, or a range table {start, stop, num} (both ends
    included) or {start, stop, step} (stop included when it falls on a step)."""
    key = f"{where}.{name}"
    if isinstance(raw, list):
        if not raw:
            raise UsageError(f"{key}: an empty list; fix: give at least one value")
        return raw
    if isinstance(raw, dict):
        unknown = set(raw) - {"start", "stop", "num", "step", "log"}
        if unknown:
            raise UsageError(f"{key}.{sorted(unknown)[0]}: unknown key; fix: a range is "
                             "{ start = A, stop = B, num = N } or { start = A, stop = B, step = S }")
        try:
            start, stop = float(raw["start"]), float(raw["stop"])
        except KeyError as exc:
            raise UsageError(f"{key}: a range needs {exc.args[0]}; fix: "
                             "{ start = A, stop = B, num = N }") from None
        except (TypeError, ValueError):
            raise UsageError(f"{key}: start and stop must be numbers") from None
        if ("num" in raw) == ("step" in raw):
            raise UsageError(f"{key}: give either num or step")
        if "num" in raw:
            num = raw["num"]
            if not isinstance(num, int) or isinstance(num, bool) or num < 1:
                raise UsageError(f"{key}.num: {num!r} must be an integer >= 1")
            if raw.get("log"):
                if start <= 0 or stop <= 0:
                    raise UsageError(f"{key}: a log range needs start and stop > 0")
                return [start * (stop / start) ** (i / max(num - 1, 1)) for i in range(num)]
            return [start + (stop - start) * i / max(num - 1, 1) for i in range(num)]
        step = raw["step"]
        if not isinstance(step, (int, float)) or isinstance(step, bool) or step == 0 or \
                (stop - start) / step < 0:
            raise UsageError(f"{key}.step: {step!r} must be a number that goes from start to stop")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        return [start + i * step for i in range(n)]
    raise UsageError(f"{key}: {raw!r} is neither a list nor a range; fix: e.g. "
                     f"{name} = [1, 2] or {name} = {{ start = 1, stop = 4, num = 4 }}")


def _distribution(name: str, raw: Any, where: str) -> dict:
    key = f"{where}.{name}"
    if not isinstance(raw, dict) or "dist" not in raw:
        raise UsageError(f"{key}: a random dimension is a table with dist; fix: e.g. {name} = "
                         "{ dist = \"uniform\", low = 0.7, high = 1.3 }")
    dist = raw["dist"]
    if dist not in DISTRIBUTIONS:
        raise UsageError(f"{key}.dist: {dist!r} unknown; fix: use one of "
                         f"{', '.join(DISTRIBUTIONS)}")
    wanted = DISTRIBUTIONS[dist]
    extra = set(raw) - {"dist", *wanted}
    if extra:
        raise UsageError(f"{key}.{sorted(extra)[0]}: unknown key for {dist}; fix: give "
                         f"{' and '.join(wanted)}")
    out = {"dist": dist}
    for p in wanted:
        v = raw.get(p)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            raise UsageError(f"{key}.{p}: {'missing' if v is None else repr(v)}; fix: a number")
        out[p] = float(v)
    if dist in ("uniform", "loguniform") and not out["low"] < out["high"]:
        raise UsageError(f"{key}: low must be below high")
    if dist == "loguniform" and out["low"] <= 0:
        raise UsageError(f"{key}.low: a log-uniform draw needs low > 0")
    if dist == "normal" and out["std"] < 0:
        raise UsageError(f"{key}.std: must be >= 0")
    return out


def draws(random: dict[str, dict], samples: int, seed: int) -> list[dict[str, float]]:
    """samples draws of every random dimension, from numpy's default generator seeded with
    seed: draw i takes, for each dimension in the file's order, its next number."""
    import numpy as np
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(samples):
        d = {}
        for name, r in random.items():
            if r["dist"] == "uniform":
                v = rng.uniform(r["low"], r["high"])
            elif r["dist"] == "normal":
                v = rng.normal(r["mean"], r["std"])
            else:
                v = math.exp(rng.uniform(math.log(r["low"]), math.log(r["high"])))
            d[name] = float(v)
        out.append(d)
    return out


def _param_defs() -> dict:
    from offboard import params as P
    return {p.name: p for p in P.OFFBOARD_PARAMS}


def point_spec(values: dict[str, Any], study_id: str = "", index: int = 0):
    """The CampaignSpec of one point's values (base and varied, flattened); UsageError naming
    the dimension when a value does not fit."""
    from gcs_cli.campaign import CampaignSpec
    from gcs_cli.connection import GcsError
    from mavcore.model.trajectories import TrajectoryError, typed_overrides
    traj = values.get("traj", "lemniscate")
    sets = {k[4:]: v for k, v in values.items() if k.startswith("set.")}
    try:
        traj_set = typed_overrides(traj, {k: (str(v) if not isinstance(v, (int, float, str))
                                              else v) for k, v in sets.items()})
    except TrajectoryError as exc:
        raise UsageError(f"set: {exc}") from None
    gains = {}
    for k, v in values.items():
        if k.startswith("gain."):
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise UsageError(f"{k}: {v!r} is not a number")
            gains[k[5:]] = float(v)
            d = _param_defs().get(k[5:])
            if d is not None and not d.min <= float(v) <= d.max:
                raise UsageError(f"{k}: {v!r} out of the parameter's range [{d.min:g}, "
                                 f"{d.max:g}] (`offboard --list-params`)")
    iterations = values.get("iterations", 1)
    if not isinstance(iterations, int) or isinstance(iterations, bool):
        raise UsageError(f"iterations: {iterations!r} must be an integer")
    seed = values.get("seed")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise UsageError(f"seed: {seed!r} must be a non-negative integer")
    for k in ("mismatch.mass_scale", "mismatch.inertia_scale", "disturbance_scale"):
        v = values.get(k)
        if v is not None and (not isinstance(v, (int, float)) or isinstance(v, bool) or
                              not v > 0 and k.startswith("mismatch") or not math.isfinite(v)):
            raise UsageError(f"{k}: {v!r} must be a {'positive ' if 'mismatch' in k else ''}"
                             "number")
    for k in ("controller", "airframe", "scenario", "reset"):
        if k in values and not isinstance(values[k], str):
            raise UsageError(f"{k}: {values[k]!r} must be a name (a string)")
    spec = CampaignSpec(traj=str(traj), traj_set=traj_set,
                        controller=str(values.get("controller", "sm_ailc")), gains=gains,
                        iterations=iterations, scenario=values.get("scenario", "calm"),
                        seed=seed, airframe=values.get("airframe", "x500"),
                        reset=values.get("reset", "sim"),
                        rate_hz=float(values.get("rate_hz", 100.0)),
                        name=f"sweep {study_id} point {index}" if study_id else "")
    try:
        spec.validate()
    except GcsError as exc:
        raise UsageError(str(exc).replace("--", "")) from None
    return spec


def parse(text: str, source: str = "study", default_id: str = "") -> Study:
    """A study from the text of a study file; UsageError naming the key at the first problem.
    Every point's campaign is checked (names, gains, trajectory parameters, airframes,
    scenarios) before this returns."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UsageError(f"{source}: not TOML: {exc}; fix: see docs/sweeps.md") from None
    return from_dict(data, source, default_id)


def check_id(sid: object, where: str) -> str:
    """A study id: letters, digits, - _ . (it names a directory of plots)."""
    if not isinstance(sid, str) or not sid or not all(c.isalnum() or c in "-_." for c in sid):
        raise UsageError(f"{where}: {sid!r}; fix: a name of letters, digits, - _ .")
    return sid


def from_dict(data: dict, source: str = "study", default_id: str = "") -> Study:
    from mavcore.model.trajectories.fields import did_you_mean
    for key in data:
        if key not in TOP_KEYS:
            raise UsageError(f"{source}: {key}: unknown table{did_you_mean(key, list(TOP_KEYS))};"
                             f" fix: use {', '.join(TOP_KEYS)}")
    for key in TOP_KEYS:
        if key in data and not isinstance(data[key], dict):
            raise UsageError(f"{source}: {key}: must be a table ([{key}])")
    head = data.get("study", {})
    for key in head:
        if key not in STUDY_KEYS:
            raise UsageError(f"{source}: study.{key}: unknown key"
                             f"{did_you_mean(key, list(STUDY_KEYS))}; fix: use "
                             f"{', '.join(STUDY_KEYS)}")
    sid = check_id(head.get("id", default_id), f"{source}: study.id")
    seed, samples = head.get("seed", 0), head.get("samples", 0)
    for key, v in (("seed", seed), ("samples", samples)):
        if not isinstance(v, int) or isinstance(v, bool) or v < 0:
            raise UsageError(f"{source}: study.{key}: {v!r} must be an integer >= 0")
    base = _flatten(data.get("base", {}), "base")
    for name, value in base.items():
        if name not in BASE_ONLY:
            _check_dimension(name, "base")
        if isinstance(value, (list, dict)):
            raise UsageError(f"{source}: base.{name}: one value in [base]; fix: put a list "
                             "under [grid]")
    grid = {name: _values(name, raw, "grid") for name, raw in
            _flatten(data.get("grid", {}), "grid").items()}
    random = {name: _distribution(name, raw, "random") for name, raw in
              _flatten(data.get("random", {}), "random").items()}
    for name in (*grid, *random):
        _check_dimension(name, "grid" if name in grid else "random")
        if name in CAMPAIGN_KEYS[:4] and name in random:
            raise UsageError(f"{source}: random.{name}: names cannot be drawn; fix: list them "
                             "under [grid]")
    both = set(grid) & set(random)
    if both:
        raise UsageError(f"{source}: {sorted(both)[0]}: in [grid] and [random]; fix: keep one")
    if random and samples < 1:
        raise UsageError(f"{source}: study.samples: [random] needs samples >= 1 draws")
    if samples and not random:
        raise UsageError(f"{source}: study.samples: {samples} draws of nothing; fix: add "
                         "[random] dimensions or drop samples")
    n = math.prod(len(v) for v in grid.values()) * max(samples, 1)
    if n > MAX_POINTS:
        raise UsageError(f"{source}: {n} points; fix: at most {MAX_POINTS} in one study")
    study = Study(id=sid, description=str(head.get("description", "")), base=base, grid=grid,
                  random=random, seed=seed, samples=samples, tlogs=bool(head.get("tlogs", False)),
                  metric=str(head.get("metric", "RMSE_POS")))
    study.points = list(_points(study))
    _check_points(study, source)
    return study


def _points(study: Study) -> Iterable[Point]:
    drawn = draws(study.random, study.samples, study.seed) if study.random else [{}]
    names = list(study.grid)
    index = 0
    for combo in itertools.product(*(study.grid[n] for n in names)):
        for d in drawn:
            yield Point(index, {**dict(zip(names, combo)), **d})
            index += 1


def _check_points(study: Study, source: str) -> None:
    """Every distinct campaign of the study checked once (names, gains, the trajectory, the
    airframe, the scenario file the point derives)."""
    from gcs_cli.args import check_airframe
    from gcs_cli import sweep_scenario
    seen_air, seen_scn = set(), set()
    for point in study.points:
        values = {**study.base, **point.params}
        try:
            spec = point_spec(values, study.id, point.index)
            if spec.airframe not in seen_air:
                check_airframe(spec.airframe, "airframe")
                seen_air.add(spec.airframe)
            key = (spec.scenario, "disturbance_scale" in values)
            if key not in seen_scn:
                sweep_scenario.derive(spec.scenario, values)
                seen_scn.add(key)
        except (UsageError, FilesError) as exc:
            where = f" (point {point.index}: {point.label()})" if point.params else ""
            raise type(exc)(f"{source}: {exc}{where}") from None


def load(path: str | Path) -> Study:
    """A study file read and checked (FilesError if it cannot be read, UsageError otherwise)."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise FilesError(f"cannot read {p}: {exc.strerror or exc}; fix: check the path") from None
    return parse(text, str(p), default_id=p.stem)


def as_dict(study: Study) -> dict:
    return {k: v for k, v in asdict(study).items() if k != "points"}
