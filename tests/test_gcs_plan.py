"""`gcs plan`: summary and verdict per kind, exit codes 0/1/2/3, --csv, --plot, --help.

Runs in-process through gcs_cli.cli (the parser and main that `gcs` runs), plus one run as a real
process.
"""
from __future__ import annotations

import argparse
import csv
import math

import pytest

from gcs_cli import cli
from helpers.process import gcs
from mavcore.model.trajectories import (CSV_COLUMNS, KINDS, describe, make_trajectory, sample_times,
                                   summarize)


def plan(*argv: str, capsys) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of `gcs plan ARGV`, run by cli.main as the command is."""
    code = cli.main(["plan", *argv])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("kind", list(KINDS))
def test_every_kind_is_feasible_on_x500_with_its_summary(kind, capsys):
    code, out, _ = plan(kind, capsys=capsys)
    expected = summarize(make_trajectory(kind), "x500")
    assert code == 0
    assert f"duration {expected.duration_s:.2f} s" in out
    assert f"peak speed  {expected.peak_speed_m_s:7.2f} m/s    at t={expected.peak_speed_t_s:.2f}" \
        in out
    assert f"peak accel  {expected.peak_acc_m_s2:7.2f} m/s^2" in out
    assert f"peak tilt   {math.degrees(expected.peak_tilt_rad):7.1f} deg" in out
    assert f"peak thrust {expected.peak_thrust_n:7.1f} N" in out
    assert f"verdict     {expected.verdict}" in out and "feasible on x500" in out


def test_infeasible_exits_1_with_quantity_and_time(capsys):
    sets = ("--set", "radius_m=1", "--set", "period_s=1")
    code, out, err = plan("circle", *sets, "--airframe", "seed000", capsys=capsys)
    verdict = summarize(make_trajectory("circle", {"radius_m": 1, "period_s": 1}),
                        "seed000").verdict
    assert code == 1
    assert verdict.startswith("infeasible on seed000")
    assert f"gcs plan: {verdict}" in err.splitlines()
    assert "thrust" in verdict and "tilt" in verdict and "at t=" in verdict
    assert f"verdict     {verdict}" in out


@pytest.mark.parametrize("argv, expected", [
    (("circle", "--set", "radus_m=2"), "did you mean 'radius_m'?"),
    (("circl",), "did you mean 'circle'?"),
    (("circle", "--set", "radius_m=big"), "radius_m='big' is not a number"),
    (("square", "--set", "profile=smoth"), "did you mean 'smooth'?"),
    (("circle", "--set", "radius_m"), "expected key=value"),
    (("circle", "--airframe", "x5000"), "no such airframe"),
    (("circle", "--dt", "0"), "dt_s=0.0 must be a positive"),
])
def test_bad_input_exits_2_with_one_readable_line(argv, expected, capsys):
    code, out, err = plan(*argv, capsys=capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gcs plan: ") and expected in lines[0]


def test_csv_and_plot_are_written(tmp_path, capsys):
    png, table = tmp_path / "helix.png", tmp_path / "helix.csv"
    code, out, _ = plan("helix", "--dt", "0.05", "--csv", str(table), "--plot", str(png),
                        capsys=capsys)
    assert code == 0
    with open(table, newline="") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) - 1 == len(sample_times(make_trajectory("helix").duration_s, 0.05))
    assert float(rows[1][0]) == 0.0 and float(rows[-1][0]) == pytest.approx(25.0)
    data = png.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 20_000
    assert f"plot        {png}" in out and f"csv         {table}" in out


def test_unwritable_output_is_one_line_exit_3(tmp_path, capsys):
    code, _, err = plan("hover", "--csv", str(tmp_path / "no" / "dir.csv"), capsys=capsys)
    assert code == 3   # files, not "infeasible" (gcs_cli/args.py EXIT_CODES)
    assert "cannot write" in err and "fix: check the path" in err


def test_help_lists_every_kind_parameter_and_default():
    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))
    text = sub.choices["plan"].format_help()
    for option in ("--set", "--airframe", "--plot", "--csv", "--dt"):
        assert option in text
    for kind in KINDS:
        block = text.split(f"\n  {kind}\n", 1)[1]
        for info in describe(kind):
            line = next(ln for ln in block.splitlines() if ln.split()[:1] == [info.name])
            if info.default is not None:
                shown = f"{info.default:g}" if isinstance(info.default, float) \
                    else str(info.default)
                assert f"default {shown} " in line, line
            else:
                resolved = getattr(make_trajectory(kind).params, info.name)
                assert f"default auto ({resolved:g} at the defaults)" in line


def test_as_a_real_process_infeasible_exit_status():
    proc = gcs("plan", "quintic", "--set", "segment=circle")
    assert proc.returncode == 1, proc.stderr
    assert "exceeds the 35 deg tilt limit" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_step_profile_is_shown_unbounded_and_exits_1(tmp_path, capsys):
    code, out, err = plan("square", "--set", "profile=step", "--csv", str(tmp_path / "s.csv"),
                          capsys=capsys)
    assert code == 1
    lines = out.splitlines()
    assert "steps       at t=10.00, 20.00, 30.00, 40.00, 50.00 s (the reference jumps there)" \
        in lines
    for quantity in ("peak speed  unbounded", "peak accel  unbounded", "peak thrust unbounded",
                     "peak tilt   not computable"):
        assert any(ln.startswith(quantity) for ln in lines), out
    assert "feasible on x500:" not in lines[-2] and "0.00 m/s" not in out.split("steps")[1]
    assert err.startswith("gcs plan: not feasible on x500 as given: the reference steps")
    assert (tmp_path / "s.csv").is_file()      # the samples are still written
