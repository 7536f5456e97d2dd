"""summarize / samples / to_csv, the registry's error messages and the doc's parameter tables."""
from __future__ import annotations

import csv
import dataclasses
import math
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from mavcore.model.trajectories import (CSV_COLUMNS, GRAVITY_M_S2, KINDS, TrajectoryError, describe,
                                   from_spec, make_trajectory, sample_times, samples, summarize,
                                   to_csv)

DOC = Path(__file__).resolve().parent.parent / "docs" / "trajectories.md"


def _fast_circle(period_s: float):
    return make_trajectory("circle", {"radius_m": "1", "period_s": str(period_s)})


def test_too_fast_circle_is_infeasible_on_seed000_with_the_numbers():
    # |a| = r w^2 everywhere on a circle: thrust needed m sqrt((r w^2)^2 + g^2), known exactly
    w = 2 * math.pi / 1.0
    summary = summarize(_fast_circle(1.0), "seed000")
    need = 0.8 * math.hypot(w * w, GRAVITY_M_S2)
    available = 4 * 1.5e-5 * 520.0 ** 2     # seed000.toml: k_thrust * omega_max^2 * 4
    assert summary.feasible is False
    assert math.isclose(summary.peak_thrust_n, need, rel_tol=1e-9)
    assert math.isclose(summary.available_thrust_n, available, rel_tol=1e-12)
    assert math.isclose(summary.peak_tilt_rad, math.atan2(w * w, GRAVITY_M_S2), rel_tol=1e-9)
    assert re.search(rf"thrust {need:.1f} N at t=\d+\.\d\d s exceeds 90 % of the "
                     rf"{available:.1f} N available", summary.verdict), summary.verdict
    assert "tilt 76.0 deg at t=" in summary.verdict and "the 35 deg tilt limit" in summary.verdict
    assert summary.verdict.startswith("infeasible on seed000: ")


def test_verdict_gives_the_peak_time_and_when_the_limit_is_first_exceeded():
    # take-off, eq. 30: Z'' = h_d/T^2 f''(tau), f'' = 60 tau - 180 tau^2 + 120 tau^3, peak
    # 10/sqrt(3) at tau = (3 - sqrt 3)/6 (t = 1.057 s), i.e. 2.309 m/s^2.  A 1 kg frame whose
    # 90 % limit is g + 2 m/s^2 first exceeds it where f'' = 2 / 0.4 = 5: tau = 0.12889
    # (t = 0.644 s, so the first 0.01 s sample over it is t = 0.65 s).
    frame = SimpleNamespace(name="toy", mass_kg=1.0, max_total_thrust_n=(GRAVITY_M_S2 + 2) / 0.9)
    summary = summarize(make_trajectory("quintic"), frame)
    peak = GRAVITY_M_S2 + 10 / 25 * 10 / math.sqrt(3)
    assert math.isclose(summary.peak_thrust_n, peak, rel_tol=1e-4)   # sampled 3 ms off the peak
    assert (f"thrust {peak:.1f} N at t=1.06 s exceeds 90 % of the "
            f"{frame.max_total_thrust_n:.1f} N available (first at t=0.65 s)") in summary.verdict


def test_tilt_alone_can_make_it_infeasible():
    # r w^2 = g tan(40 deg): 40 deg tilt, thrust m g / cos(40) = 25.6 N < 90 % of x500's 34.2 N
    w = math.sqrt(GRAVITY_M_S2 * math.tan(math.radians(40.0)))
    summary = summarize(_fast_circle(2 * math.pi / w), "x500")
    assert summary.feasible is False
    assert "tilt 40.0 deg" in summary.verdict and "thrust" not in summary.verdict
    relaxed = summarize(_fast_circle(2 * math.pi / w), "x500", tilt_limit_deg=45.0)
    assert relaxed.feasible is True and relaxed.verdict.startswith("feasible on x500")


def test_any_object_with_mass_and_thrust_is_an_airframe():
    frame = SimpleNamespace(name="toy", mass_kg=1.0, max_total_thrust_n=10.5)
    hover = make_trajectory("hover")
    assert summarize(hover, frame).feasible is False    # 9.8 N > 0.9 * 10.5 N
    assert summarize(hover, frame, thrust_margin=1.0).feasible is True
    with pytest.raises(TrajectoryError, match="max_total_thrust_n"):
        summarize(hover, SimpleNamespace(mass_kg=1.0))
    with pytest.raises(TrajectoryError, match="thrust_margin"):
        summarize(hover, frame, thrust_margin=1.5)


def test_without_airframe_there_is_no_verdict_but_the_peaks():
    summary = summarize(make_trajectory("quintic"))
    assert summary.feasible is None and summary.peak_thrust_n is None
    assert summary.verdict.startswith("no airframe given")
    assert math.isclose(summary.peak_speed_m_s, 3.75, rel_tol=1e-12)  # 1.875 h_d / T at t = T/2
    assert summary.peak_speed_t_s == pytest.approx(2.5)
    assert summary.start_speed_m_s == 0.0
    assert summarize(make_trajectory("lemniscate")).start_speed_m_s > 3.0


def test_sample_times_include_both_ends():
    assert sample_times(1.0, 0.25) == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert sample_times(1.0, 0.3) == pytest.approx([0.0, 0.3, 0.6, 0.9, 1.0])
    assert len(samples(make_trajectory("hover"), 0.01)) == 1001
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(TrajectoryError, match="dt_s"):
            sample_times(1.0, bad)


def test_csv_reads_back_exactly(tmp_path):
    traj = make_trajectory("square")
    path = tmp_path / "square.csv"
    rows = to_csv(traj, path, dt_s=0.5)
    with open(path, newline="") as f:
        table = list(csv.reader(f))
    assert tuple(table[0]) == CSV_COLUMNS and len(CSV_COLUMNS) == 19
    assert rows == len(table) - 1 == 121
    for row, s in zip(table[1:], samples(traj, 0.5)):
        flat = [s.t_s, *(v for vec in s[1:6] for v in vec), *s[6:]]
        assert [float(v) for v in row] == flat


# -- registry -------------------------------------------------------------------------------------
def test_unknown_kind_lists_the_kinds_and_guesses():
    with pytest.raises(TrajectoryError) as err:
        make_trajectory("lemniscat")
    assert "did you mean 'lemniscate'" in str(err.value)
    assert all(kind in str(err.value) for kind in KINDS)


def test_cli_strings_are_converted_to_the_field_type():
    traj = make_trajectory("circle", {"radius_m": "2.5", "heading": " tangent ", "period_s": 4})
    assert traj.params.radius_m == 2.5 and traj.params.heading == "tangent"
    assert type(traj.params.period_s) is float


@pytest.mark.parametrize("spec,match", [
    ({"params": {}}, "kind"),
    ({"kind": "hover", "extra": 1}, "kind"),
    ({"kind": "hover", "params": [1]}, "params"),
    ({"kind": "hover", "params": {"yaw": 1.0}}, "did you mean 'yaw_rad'"),
    (["hover"], "mapping"),
])
def test_bad_specs_are_rejected(spec, match):
    with pytest.raises(TrajectoryError, match=match):
        from_spec(spec)


def test_spec_without_params_takes_the_defaults():
    assert from_spec({"kind": "helix"}).params == make_trajectory("helix").params


# -- docs/trajectories.md -----------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_doc_tables_list_every_parameter_with_its_default(kind):
    text = DOC.read_text()
    section = text.split(f"\n## `{kind}`")[1].split("\n## ")[0]
    resolved = dataclasses.asdict(make_trajectory(kind).params)
    for row in describe(kind):
        default = resolved[row.name]
        shown = default if isinstance(default, str) else f"{default:g}"
        assert f"| `{row.name}` | {shown} |" in section, (kind, row.name, shown)


# -- references that step ------------------------------------------------------------------------
def test_square_step_profile_is_unbounded_not_feasible():
    """The issue: `square --set profile=step` reported peaks 0 and "feasible". Its rows are
    steps (infinite speed and acceleration); the summary says so and what it can bound."""
    step = make_trajectory("square", {"profile": "step"})
    assert step.jumps_s() == (10.0, 20.0, 30.0, 40.0, 50.0)
    s = summarize(step, "x500")
    assert s.jumps_t_s == step.jumps_s() and s.feasible is False
    assert s.peak_speed_m_s == s.peak_acc_m_s2 == s.peak_thrust_n == math.inf
    assert math.isnan(s.peak_tilt_rad) and s.peak_speed_t_s == 10.0
    assert s.verdict.startswith("not feasible on x500 as given: the reference steps (jumps in "
                                "position or yaw) at t=10.00, 20.00, 30.00, 40.00, 50.00 s")
    assert "the planner cannot bound them" in s.verdict
    assert "between the steps (feasible on x500): peak thrust 19.6 N" in s.verdict
    none = summarize(step)
    assert none.feasible is None and none.verdict.startswith("no airframe given: the reference")


def test_jumps_are_only_those_within_the_duration_and_smooth_kinds_have_none():
    assert make_trajectory("square", {"profile": "step", "duration_s": 25}).jumps_s() == \
        (10.0, 20.0)
    for kind in KINDS:
        traj = make_trajectory(kind)
        assert traj.jumps_s() == () and summarize(traj, "x500").jumps_t_s == ()


def test_typed_overrides_are_the_fields_types():
    from mavcore.model.trajectories import typed_overrides
    assert typed_overrides("circle", {"radius_m": "1.5", "period_s": 3, "heading": "tangent"}) \
        == {"radius_m": 1.5, "period_s": 3.0, "heading": "tangent"}
    assert isinstance(typed_overrides("circle", {"period_s": 3})["period_s"], float)
    with pytest.raises(TrajectoryError, match="did you mean 'radius_m'"):
        typed_overrides("circle", {"radus_m": "1"})
    with pytest.raises(TrajectoryError, match="not a number"):
        typed_overrides("circle", {"radius_m": "big"})
