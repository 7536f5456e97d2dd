"""Contract of the trajectory family: every kind in KINDS, discovered, is checked (a contract
test that asserts the protocol for each implementation it finds, as RotorPy's own
tests/test_trajectories.py does).

Derivatives are checked against central finite differences of the next lower derivative:
D_h = (f(t+h) - f(t-h)) / 2h has error h^2 f'''/6 + O(h^4) plus round-off ~eps |f| / h.
The tolerance is 10 |D_h - D_2h| (Richardson: D_h - D_2h = -h^2 f''' / 2 + ..., three times
D_h's truncation error, and it also grows where a higher derivative jumps, e.g. at the square's
blend ends) plus 1e-6 of the derivative's own peak for round-off (eps |f| / h ~ 1e-13 |f| at
h = 1 ms).  Both terms come from the finite differences alone, so a wrong analytic derivative,
whose error is of the order of the derivative itself, cannot hide in them.
"""
from __future__ import annotations

import dataclasses
import importlib
import json
import math
import pkgutil
import subprocess
import sys

import pytest

import mavcore.model.trajectories as trajectories
from mavcore.model.trajectories import (KINDS, ReferenceSample, Trajectory, TrajectoryError, from_spec,
                                   make_trajectory, summarize)
from mavcore.model.trajectories.base import TrajectoryBase
from mavcore.model.trajectories.quintic import SEGMENTS

# Every kind at its defaults, plus the variants that change the formula (not just a number).
CASES = ([(kind, {}) for kind in KINDS]
         + [("quintic", {"segment": seg}) for seg in SEGMENTS if seg != "takeoff"]
         + [("circle", {"heading": "tangent"})])
IDS = [f"{k}-{'-'.join(map(str, o.values())) or 'default'}" for k, o in CASES]
H_S = 1e-3
N_POINTS = 40
POSITION_CHAIN = ("pos_ned_m", "vel_ned_m_s", "acc_ned_m_s2", "jerk_ned_m_s3", "snap_ned_m_s4")
YAW_CHAIN = ("yaw_rad", "yaw_rate_rad_s", "yaw_acc_rad_s2")


def _components(s: ReferenceSample, name: str) -> tuple[float, ...]:
    v = getattr(s, name)
    return v if isinstance(v, tuple) else (v,)


def _interior_times(duration_s: float) -> list[float]:
    """N_POINTS times in [2h, T - 2h] on a golden-ratio sequence (no grid aligned with knots)."""
    span = duration_s - 4 * H_S
    return [2 * H_S + span * ((0.5 + i * 0.6180339887498949) % 1.0) for i in range(N_POINTS)]


def test_kinds_are_discovered_from_the_package():
    found = {}
    for info in pkgutil.iter_modules(trajectories.__path__):
        module = importlib.import_module(f"mavcore.model.trajectories.{info.name}")
        for obj in vars(module).values():
            if (isinstance(obj, type) and issubclass(obj, TrajectoryBase)
                    and obj is not TrajectoryBase):
                found[obj.name] = obj
    assert found == KINDS


@pytest.mark.parametrize("kind,overrides", CASES, ids=IDS)
def test_protocol_and_frozen_params(kind, overrides):
    traj = make_trajectory(kind, overrides)
    assert isinstance(traj, Trajectory)
    assert traj.name == kind
    assert traj.duration_s == traj.params.duration_s > 0.0
    assert dataclasses.is_dataclass(traj.params)
    first = dataclasses.fields(traj.params)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(traj.params, first, getattr(traj.params, first))
    for t in _interior_times(traj.duration_s) + [0.0, traj.duration_s]:
        s = traj.sample(t)
        assert type(s) is ReferenceSample and s.t_s == t
        values = [v for name in POSITION_CHAIN + YAW_CHAIN for v in _components(s, name)]
        assert len(values) == 18 and all(isinstance(v, float) and math.isfinite(v)
                                         for v in values)


@pytest.mark.parametrize("chain", [POSITION_CHAIN, YAW_CHAIN], ids=["position", "yaw"])
@pytest.mark.parametrize("kind,overrides", CASES, ids=IDS)
def test_derivatives_match_finite_differences(kind, overrides, chain):
    traj = make_trajectory(kind, overrides)
    times = _interior_times(traj.duration_s)
    for lower, higher in zip(chain, chain[1:]):
        peak = max(max(abs(v) for v in _components(traj.sample(t), higher)) for t in times)
        for t in times:
            f = {d: _components(traj.sample(t + d * H_S), lower) for d in (-2, -1, 1, 2)}
            analytic = _components(traj.sample(t), higher)
            for i, a in enumerate(analytic):
                d_h = (f[1][i] - f[-1][i]) / (2 * H_S)
                d_2h = (f[2][i] - f[-2][i]) / (4 * H_S)
                tol = 10 * abs(d_h - d_2h) + 1e-6 * (1.0 + peak)
                assert abs(a - d_h) <= tol, (f"{higher}[{i}] at t={t:.4f}: analytic {a!r}, "
                                             f"finite difference {d_h!r}, tol {tol:.3g}")


@pytest.mark.parametrize("kind,overrides", CASES, ids=IDS)
def test_holds_the_boundary_state_at_rest_outside_the_duration(kind, overrides):
    traj = make_trajectory(kind, overrides)
    start, end = traj.sample(0.0), traj.sample(traj.duration_s)
    for t, edge in ((-1.0, start), (-1e-9, start), (traj.duration_s + 1e-9, end),
                    (traj.duration_s + 100.0, end)):
        held = traj.sample(t)
        assert held.t_s == t
        assert held.pos_ned_m == edge.pos_ned_m and held.yaw_rad == edge.yaw_rad
        assert held[2:6] == ((0.0, 0.0, 0.0),) * 4
        assert held.yaw_rate_rad_s == held.yaw_acc_rad_s2 == 0.0
    first = traj.start_sample()
    assert first == traj.sample(-5.0)._replace(t_s=0.0)
    assert first.pos_ned_m == start.pos_ned_m and first.yaw_rad == start.yaw_rad
    with pytest.raises(TrajectoryError, match="NaN"):
        traj.sample(math.nan)


@pytest.mark.parametrize("kind,overrides", CASES, ids=IDS)
def test_spec_round_trips_through_json(kind, overrides):
    traj = make_trajectory(kind, overrides)
    spec = traj.to_spec()
    assert spec["kind"] == kind
    assert all(isinstance(v, (float, str)) for v in spec["params"].values())
    again = from_spec(json.loads(json.dumps(spec)))
    assert again.to_spec() == spec and again.params == traj.params
    for t in _interior_times(traj.duration_s)[:8]:
        assert again.sample(t) == traj.sample(t)


@pytest.mark.parametrize("kind", KINDS)
def test_unknown_and_misspelt_keys_name_the_valid_ones(kind):
    keys = [f.name for f in dataclasses.fields(KINDS[kind].Params)]
    with pytest.raises(TrajectoryError) as err:
        make_trajectory(kind, {"no_such_key": "1"})
    assert all(k in str(err.value) for k in keys)
    misspelt = keys[0][:-1]
    with pytest.raises(TrajectoryError, match=f"did you mean '{keys[0]}'"):
        make_trajectory(kind, {misspelt: "1"})


@pytest.mark.parametrize("kind", KINDS)
def test_bad_values_are_rejected(kind):
    fields = dataclasses.fields(KINDS[kind].Params)
    numbers = [f.name for f in fields if f.metadata["choices"] is None]
    choices = [f.name for f in fields if f.metadata["choices"] is not None]
    for key in numbers:
        for bad in ("nan", "inf", "abc", True, [1.0]):
            with pytest.raises(TrajectoryError, match=key):
                make_trajectory(kind, {key: bad})
    for bad in ("-1", "0", -2.5):
        with pytest.raises(TrajectoryError, match="duration_s"):
            make_trajectory(kind, {"duration_s": bad})
    for key in choices:
        for bad in (3.0, "no_such_choice"):
            with pytest.raises(TrajectoryError, match=key):
                make_trajectory(kind, {key: bad})


@pytest.mark.parametrize("kind", KINDS)
def test_defaults_are_feasible_on_x500(kind):
    summary = summarize(make_trajectory(kind), "x500")
    assert summary.feasible is True, summary.verdict


def test_package_imports_without_pymavlink_or_the_plant():
    code = ("import sys; sys.modules['pymavlink'] = None; import mavcore.model.trajectories; "
            "assert 'sitl_plant' not in sys.modules, 'imports the plant'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=30)
