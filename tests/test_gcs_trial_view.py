"""`gcs trial list | show | compare | export` (gcs_cli/trial_view.py), parsed by the argparse
subcommands add_trial_view_commands registers, on a real store with real tlogs."""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
from pathlib import Path

import pytest

from gcs_cli.connection import GcsError
from gcs_cli.store import Store, add_store_argument
from gcs_cli.trial_view import add_trial_view_commands, format_table
from helpers.process import gcs
from helpers.store import build_campaign, config


def parser(common=None) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="gcs trial")
    add_trial_view_commands(ap.add_subparsers(dest="trial_command", required=True), common)
    return ap


def run(argv, capsys) -> str:
    args = parser().parse_args(argv)
    assert args.fn(args) == 0
    return capsys.readouterr().out


@pytest.fixture
def root(tmp_path) -> Path:
    with Store.open(tmp_path / "store") as s:
        build_campaign(s, iterations=3)
        build_campaign(s, iterations=2, errors_m=[0.3, 0.2], controller="pd_ilc",
                       scenario="calm", name="pd")
        running = s.create_campaign(config(name="half", iterations=4))
        s.begin_iteration(running, 0, 1.0)
    return tmp_path / "store"


def test_format_table_aligns():
    text = format_table(("k", "name", "v"), [(1, "a", 0.5), (10, "long name", None)])
    assert text.splitlines() == [" k  name            v",
                                 "--  ---------  ------",
                                 " 1  a          0.5000",
                                 "10  long name       -"]


def test_format_table_keeps_one_number_of_decimals_per_column():
    """The issue's `0.211` beside `0.07313`: a column shares its decimals, given or chosen for
    four significant digits of its largest value."""
    rows = [(0.211, 0.211, 12.5), (0.07313, 0.07313, 0.0093)]
    lines = format_table(("auto", "given", "wide"), rows, [None, 3]).splitlines()
    assert [ln.split() for ln in lines[2:]] == [["0.2110", "0.211", "12.50"],
                                                ["0.0731", "0.073", "0.01"]]


def test_list(root, capsys):
    lines = run(["list", "--store", str(root)], capsys).splitlines()
    assert lines[0].split() == ["id", "created", "(UTC)", "name", "status", "trajectory",
                                "controller", "scenario", "iters", "first", "RMSE", "m", "last",
                                "RMSE", "m"]
    rows = [ln.split() for ln in lines[2:]]
    assert [r[0] for r in rows] == ["1", "2", "3"]
    assert rows[0][3:9] == ["lem", "done", "lemniscate", "sm_ailc", "seed000", "3/3"]
    assert rows[1][3:9] == ["pd", "done", "lemniscate", "pd_ilc", "calm", "2/2"]
    # the campaign of this (live) process stays running; nothing done yet: no RMSE
    assert rows[2][3:] == ["half", "running", "lemniscate", "sm_ailc", "seed000", "0/4", "-", "-"]
    with Store.open(root) as s:
        its = s.iterations(1)
    assert float(rows[0][9]) == pytest.approx(its[0].metrics["RMSE_POS"], abs=5e-4)
    assert float(rows[0][10]) == pytest.approx(its[2].metrics["RMSE_POS"], abs=5e-4)
    assert float(rows[0][9]) > float(rows[0][10])
    # fixed decimals (mm) in both RMSE columns, whatever the magnitude
    assert all(len(r[c].split(".")[1]) == 3 for r in rows[:2] for c in (9, 10)), rows


def test_empty_or_absent_store(tmp_path, capsys):
    with pytest.raises(GcsError, match="no trial store at .*gcs trial run"):
        run(["list", "--store", str(tmp_path / "none")], capsys)
    Store.open(tmp_path / "empty").close()
    with pytest.raises(GcsError, match="holds no campaign yet: fly one with `gcs trial run`"):
        run(["list", "--store", str(tmp_path / "empty")], capsys)


def test_store_from_environment(root, capsys, monkeypatch):
    monkeypatch.setenv("GCS_STORE", str(root))
    assert "pd_ilc" in run(["list"], capsys)


def test_show(root, capsys):
    out = run(["show", "1", "--store", str(root)], capsys)
    assert out.startswith("campaign #1 'lem'\n")
    assert "  controller    sm_ailc\n" in out and '  gains         {"SMC_LAM_POS": 2.0}\n' in out
    assert "  iterations    3 done of 3 planned\n" in out and "  wall time     12.5 s\n" in out
    table = out.split("\n\n")[1].splitlines()
    assert table[0].split() == ["k", "status", "sim", "start", "s", "ITER", "RMSE_POS",
                                "RMSE_ATT", "EMAX_POS", "T_SETTLE", "reason"]
    assert [r.split()[:3] for r in table[2:]] == [["0", "done", "10.00"], ["1", "done", "30.00"],
                                                  ["2", "done", "50.00"]]
    assert table[2].split()[-1] == "nan"   # T_SETTLE never reached
    tlog = root.absolute() / "tlogs" / "1" / "iter_0.tlog"
    assert f"  k=0  tlog {tlog}\n" in out
    tlog.unlink()
    assert f"tlog {tlog} (missing)" in run(["show", "1", "--store", str(root)], capsys)


def test_show_running_and_errors(root, capsys):
    out = run(["show", "3", "--store", str(root)], capsys)
    assert "  iterations    0 done of 4 planned\n" in out
    assert [ln.split()[:2] for ln in out.splitlines() if ln.startswith("0 ")] == [["0", "running"]]
    with pytest.raises(GcsError, match="no campaign 42 .*gcs trial list --store"):
        run(["show", "42", "--store", str(root)], capsys)
    with pytest.raises(SystemExit):   # not a number: argparse's usage error
        parser().parse_args(["show", "one", "--store", str(root)])


def test_show_plot(root, capsys, tmp_path):
    out = run(["show", "1", "--store", str(root), "--plot", "--paper", "000",
               "--out-dir", str(tmp_path / "figs")], capsys)
    plotted = [Path(ln.strip()) for ln in out.split("\nplots:\n")[1].splitlines()]
    assert [p.name for p in plotted] == ["path3d_k0.png", "path3d_k1.png", "path3d_k2.png",
                                         "error.png", "rmse.png"]
    assert all(p.is_file() and p.stat().st_size > 10_000 for p in plotted)
    (root / "tlogs" / "1" / "iter_2.tlog").unlink()
    with pytest.raises(GcsError, match="tlog missing for k=2"):
        run(["show", "1", "--store", str(root), "--plot"], capsys)


def test_compare(root, capsys):
    out = run(["compare", "1", "2", "--store", str(root)], capsys)
    lines = out.splitlines()
    assert lines[0].split() == ["k", "#1", "lem", "#2", "pd"]
    rows = [ln.split() for ln in lines[2:5]]
    assert [r[0] for r in rows] == ["0", "1", "2"] and rows[2][2] == "-"   # pd flew only 2
    assert float(rows[0][2]) > float(rows[1][2]) > 0
    assert "#1 sm_ailc/seed000, #2 pd_ilc/calm" in out
    png = Path(lines[-1].removeprefix("plot: "))
    assert png == root / "plots" / "compare_1_2.png" and png.stat().st_size > 10_000
    assert "plot:" not in run(["compare", "1", "2", "--no-plot", "--store", str(root)], capsys)
    with pytest.raises(GcsError, match="no campaign 7"):
        run(["compare", "1", "7", "--store", str(root)], capsys)
    with pytest.raises(GcsError, match="have no done iteration"):
        run(["compare", "3", "--store", str(root)], capsys)


def test_export_csv_round_trips_the_metrics(root, capsys):
    text = run(["export", "1", "--store", str(root)], capsys)
    rows = list(csv.DictReader(io.StringIO(text)))
    with Store.open(root) as s:
        its = s.iterations(1)
    assert [r["k"] for r in rows] == ["0", "1", "2"]
    for r, it in zip(rows, its):
        assert (r["controller"], r["scenario"], r["trajectory"], r["seed"]) == \
            ("sm_ailc", "seed000", "lemniscate", "7")
        assert float(r["RMSE_POS"]) == it.metrics["RMSE_POS"]   # exactly: repr
        assert math.isnan(float(r["T_SETTLE"]))
        assert json.loads(r["trajectory_spec"])["kind"] == "lemniscate"
        assert r["tlog_path"] == str(it.tlog_path)


def test_export_json_to_file(root, capsys, tmp_path):
    out_file = tmp_path / "c2.json"
    msg = run(["export", "2", "--store", str(root), "--out", str(out_file)], capsys)
    assert msg == f"wrote {out_file} (json, 2 iterations)\n"
    doc = json.loads(out_file.read_text())   # strict JSON: NaN became null
    assert doc["campaign"]["controller"] == "pd_ilc" and doc["campaign"]["gains"]
    assert [it["k"] for it in doc["iterations"]] == [0, 1]
    assert doc["iterations"][0]["metrics"]["T_SETTLE"] is None
    assert doc["iterations"][1]["metrics"]["ITER"] == 1.0
    with pytest.raises(GcsError, match="cannot write .*pick a writable --out FILE"):
        run(["export", "2", "--store", str(root), "--out", str(tmp_path / "no" / "x.csv")],
            capsys)


def test_common_parent_may_carry_the_store_option(root, capsys):
    common = argparse.ArgumentParser(add_help=False)
    add_store_argument(common)
    args = parser(common).parse_args(["list", "--store", str(root)])
    assert args.fn(args) == 0 and "pd_ilc" in capsys.readouterr().out


def test_through_the_gcs_command_line(root):
    ok = gcs("trial", "list", "--store", root)
    assert ok.returncode == 0 and "pd_ilc" in ok.stdout, ok.stderr
    bad = gcs("trial", "show", "9", "--store", root)
    assert bad.returncode == 2 and "no campaign 9" in bad.stderr   # a bad argument
    assert len(bad.stderr.strip().splitlines()) == 1
