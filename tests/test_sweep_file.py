"""Study files (gcs_cli/sweep_file.py): the points they give, the draws, the derived scenario,
every error naming its key; the store's sweep tables and the version 1 migration; and every
error path of `gcs sweep` on the exit-code table (gcs_cli/args.py), in the style of
tests/test_gcs_exit_codes.py. Nothing here flies (tests/test_sweep_link.py does)."""
from __future__ import annotations

import sqlite3
import tomllib
from pathlib import Path

import pytest

from gcs_cli import cli, sweep_file, sweep_scenario, sweep_store
from gcs_cli.args import EXIT_FILES, EXIT_REFUSED, EXIT_USAGE, UsageError
from gcs_cli.store import SCHEMA_VERSION, Store

ROOT = Path(__file__).resolve().parent.parent
BASE = ('[base]\ntraj = "lemniscate"\nset = { duration_s = 3 }\ncontroller = "sm_ailc"\n'
        'airframe = "seed000"\nscenario = "seed000_lemniscate_feasible"\n')
MC = ('[study]\nid = "mc"\nseed = 7\nsamples = 3\n' + BASE +
      '[grid]\ncontroller = ["sm_ailc", "smc"]\n[random]\n'
      'mismatch.mass_scale = { dist = "uniform", low = 0.7, high = 1.3 }\n'
      'gain.AILC_MU = { dist = "loguniform", low = 10, high = 100 }\n')


def test_grid_times_draws_in_order_with_the_same_draws_for_each_law():
    s = sweep_file.parse(MC)
    assert len(s.points) == 6 and [p.index for p in s.points] == list(range(6))
    laws = [p.params["controller"] for p in s.points]
    assert laws == ["sm_ailc"] * 3 + ["smc"] * 3
    first = [p.params["mismatch.mass_scale"] for p in s.points[:3]]
    assert first == [p.params["mismatch.mass_scale"] for p in s.points[3:]]   # paired
    assert all(0.7 <= m <= 1.3 for m in first) and len(set(first)) == 3
    assert all(10 <= p.params["gain.AILC_MU"] <= 100 for p in s.points)
    again = sweep_file.parse(MC)
    assert [p.params for p in again.points] == [p.params for p in s.points]
    assert again.digest() == s.digest()
    other = sweep_file.parse(MC.replace("seed = 7", "seed = 8"))
    assert other.digest() != s.digest() and other.points[0].params != s.points[0].params


def test_ranges_and_the_spec_of_a_point():
    s = sweep_file.parse(BASE + '[grid]\ngain.AILC_K_P = { start = 1, stop = 4, num = 4 }\n'
                         'set.duration_s = { start = 2, stop = 3, step = 0.5 }\n', "t", "g")
    assert s.id == "g" and len(s.points) == 12
    assert s.grid["gain.AILC_K_P"] == [1.0, 2.0, 3.0, 4.0]
    assert s.grid["set.duration_s"] == [2.0, 2.5, 3.0]
    spec = s.spec(s.points[5])
    assert spec.gains == {"AILC_K_P": 2.0} and spec.traj_set["duration_s"] == 3.0
    assert spec.airframe == "seed000" and spec.name == "sweep g point 5"


def test_the_derived_scenario_carries_the_point_and_reads_back():
    text = sweep_scenario.derive("seed003_case2", {"mismatch.mass_scale": 0.8,
                                                   "disturbance_scale": 2.0})
    data = tomllib.loads(text)
    assert data["mismatch"] == {"mass_scale": 0.8, "inertia_scale": 1.3}
    assert data["disturbance"][0]["torque_x"] == "2.0*(0.5*cos(0.7*t))"
    assert data["airframe"] == "seed003"
    assert sweep_scenario.derive("calm", {"seed": 3}) is None   # nothing to change: the name
    from sitl_plant.environment import load_scenario   # the plant reads it as it reads its own
    p = Path(__file__).parent / "_derived.toml"
    try:
        p.write_text(text)
        assert load_scenario(p).mismatch.mass_scale == 0.8
    finally:
        p.unlink()


@pytest.mark.parametrize("text, words", [
    (BASE + "[grid]\ngain.AILC_MUU = [1, 2]\n", ("grid.gain.AILC_MUU", "did you mean 'AILC_MU'")),
    (BASE + "[grid]\ncontrolr = ['smc']\n", ("grid.controlr", "did you mean 'controller'")),
    (BASE + "[grid]\ngain.AILC_MU = []\n", ("grid.gain.AILC_MU", "empty")),
    (BASE + "[grid]\ngain.AILC_MU = { start = 1, stop = 2 }\n", ("either num or step",)),
    (BASE + "[grid]\ncontroller = ['nope']\n", ("unknown controller 'nope'", "point 0")),
    (BASE + "[grid]\nset.radius_m = [1]\n", ("unknown parameter 'radius_m'",)),
    (BASE + "[grid]\nairframe = ['x5000']\n", ("no such airframe", "did you mean 'x500'")),
    (BASE + "[grid]\nscenario = ['seed003_cas2']\n", ("did you mean 'seed003_case2'",)),
    (BASE + "[random]\nmismatch.mass_scale = { dist = 'gauss', low = 1, high = 2 }\n",
     ("random.mismatch.mass_scale.dist", "uniform")),
    (BASE + "[study]\nsamples = 2\n[random]\nseed = { dist = 'uniform', low = 1, high = 2 }\n",
     ("must be a non-negative integer",)),
    (BASE + "[random]\ngain.AILC_MU = { dist = 'normal', mean = 1, std = 1 }\n",
     ("study.samples", "needs samples >= 1")),
    (BASE + "[grid]\ndisturbance_scale = [2]\n[base.x]\n", ("base.x", "unknown dimension")),
    ('[study]\nidd = "x"\n' + BASE, ("study.idd", "did you mean 'id'")),
    ('[studdy]\n' + BASE, ("studdy: unknown table",)),
    ("[base\n", ("not TOML",)),
])
def test_every_error_names_its_key(text, words):
    with pytest.raises(UsageError) as exc:
        sweep_file.parse(text, "s.toml", "s")
    assert all(w in str(exc.value) for w in words), str(exc.value)
    assert "\n" not in str(exc.value)


def test_disturbance_scale_of_a_non_expression_disturbance_is_refused(tmp_path):
    f = tmp_path / "step.toml"
    f.write_text('description = "d"\n[[disturbance]]\nkind = "step"\ntime_s = 1\n'
                 'force_x = 1\n')
    with pytest.raises(UsageError, match=r"disturbance\[0\] is of kind 'step'"):
        sweep_scenario.derive(str(f), {"disturbance_scale": 2.0})


def test_shipped_studies_are_valid():
    files = sorted((ROOT / "studies" / "sweeps").glob("*.toml"))
    assert len(files) >= 2
    for f in files:
        s = sweep_file.load(f)
        assert s.points and s.description


def test_a_version_1_store_is_migrated_in_place(tmp_path):
    Store.open(tmp_path).close()
    db = sqlite3.connect(tmp_path / "trials.db")
    db.execute("DROP TABLE sweep_points")
    db.execute("DROP TABLE sweeps")
    db.execute("UPDATE schema_version SET version = 1")
    db.commit()
    db.close()
    with Store.open(tmp_path) as store:
        assert store._db.execute("SELECT version FROM schema_version").fetchall() == \
            [(SCHEMA_VERSION,)]
        s = sweep_file.parse(BASE + "[grid]\ngain.AILC_MU = [1, 2]\n", "t", "m")
        assert sweep_store.begin(store, s) == (True, [0, 1])
        assert [p.status for p in sweep_store.points(store, "m")] == ["pending", "pending"]


def test_a_rerun_resumes_and_another_definition_is_refused(tmp_path):
    s = sweep_file.parse(BASE + "[grid]\ngain.AILC_MU = [1, 2, 3]\n", "t", "r")
    with Store.open(tmp_path) as store:
        sweep_store.begin(store, s)
        sweep_store.record(store, s, {"index": 1, "status": "done", "reason": "", "worker": "w",
                                      "wall_s": 1.0, "campaign": {"airframe": "seed000",
                                                                   "seed": 0, "wall_s": 1.0,
                                                                   "sim_s": 3.0},
                                      "iterations": [{"k": 0, "status": "done", "reason": None,
                                                      "metrics": {"RMSE_POS": 0.5},
                                                      "sim_start_s": 1.0, "sim_end_s": 4.0}]},
                           s.spec(s.points[1]))
        sweep_store.record(store, s, {"index": 2, "status": "failed", "reason": "diverged",
                                      "worker": "w", "wall_s": 1.0, "campaign": None,
                                      "iterations": []}, s.spec(s.points[2]))
        sweep_store.finish(store, "r", "interrupted", 2.0)
        assert sweep_store.begin(store, s) == (False, [0])
        assert sweep_store.begin(store, s, retry_failed=True) == (False, [0, 2])
        pts = sweep_store.points(store, "r")
        assert pts[1].iterations[0]["metrics"] == {"RMSE_POS": 0.5}
        assert (pts[2].status, pts[2].reason) == ("failed", "diverged")
        assert store.campaign(pts[1].campaign_id).name == "sweep r point 1"
        changed = sweep_file.parse(BASE + "[grid]\ngain.AILC_MU = [1, 2, 4]\n", "t", "r")
        with pytest.raises(UsageError, match="another definition"):
            sweep_store.begin(store, changed)


# ---- `gcs sweep` error paths on the exit-code table -------------------------------------------
@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("sweepcodes")
    (d / "bad.toml").write_text(BASE + "[grid]\ngain.AILC_MUU = [1]\n")
    (d / "ok.toml").write_text(BASE + "[grid]\ngain.AILC_MU = [1]\n")
    (d / "fast.toml").write_text(BASE.replace("duration_s = 3", "duration_s = 3, rate_rad_s = 9")
                                 + "[grid]\ngain.AILC_MU = [1]\n")
    (d / "a_file").write_text("x")
    with Store.open(d / "store") as store:
        s = sweep_file.parse(BASE + "[grid]\ngain.AILC_MU = [1]\n", "t", "one")
        sweep_store.begin(store, s)
        sweep_store.finish(store, "one", "interrupted", 0.0)
    return {"dir": d, "store": d / "store", "file": d / "a_file"}


CASES = [
    (("sweep", "{dir}/bad.toml", "--store", "{dir}/s1"), EXIT_USAGE, ("grid.gain.AILC_MUU",)),
    (("sweep", "--traj", "lemniscate"), EXIT_USAGE, ("give a study file",)),
    (("sweep", "--traj", "circle", "--controller", "smc", "--store", "{dir}/s2"), EXIT_USAGE,
     ("no --grid",)),
    (("sweep", "--traj", "circle", "--controller", "smc", "--grid", "gain.SMC_LAM_POS",
      "--store", "{dir}/s3"), EXIT_USAGE, ("expected key=value",)),
    (("sweep", "--traj", "circle", "--controller", "smc", "--grid", "gain.SMC_LAM_POS=1:2",
      "--store", "{dir}/s3"), EXIT_USAGE, ("not a number",)),
    (("sweep", "{dir}/ok.toml", "--workers", "0"), EXIT_USAGE, ("--workers 0",)),
    (("sweep", "{dir}/ok.toml", "--scheduler", "localhost:8786"), EXIT_USAGE,
     ("tcp://HOST:8786",)),
    (("sweep", "{dir}/ok.toml", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"),
     EXIT_USAGE, ("give one of the two",)),
    (("sweep", "{dir}/ok.toml", "--id", "a b"), EXIT_USAGE, ("--id",)),
    (("sweep", "show", "nope", "--store", "{store}"), EXIT_USAGE, ("no study 'nope'",)),
    (("sweep", "export", "nope", "--store", "{store}"), EXIT_USAGE, ("no study 'nope'",)),
    (("sweep", "plot", "nope", "--store", "{store}"), EXIT_USAGE, ("no study 'nope'",)),
    (("sweep", "{dir}/missing.toml", "--store", "{dir}/s4"), EXIT_FILES, ("cannot read",)),
    (("sweep", "list", "--store", "{dir}/nowhere"), EXIT_FILES, ("no trial store",)),
    (("sweep", "{dir}/ok.toml", "--store", "{file}"), EXIT_FILES,
     ("cannot open the trial store",)),
    (("sweep", "export", "one", "--store", "{store}", "--out", "{dir}/no/x.csv"), EXIT_FILES,
     ("cannot write",)),
    (("sweep", "list", "--store", "{dir}/empty"), EXIT_FILES, ("no trial store",)),
    (("sweep", "plot", "one", "--store", "{store}"), EXIT_REFUSED, ("nothing to plot",)),
    (("sweep", "{dir}/ok.toml", "--scheduler", "tcp://127.0.0.1:9", "--store", "{dir}/s5"),
     EXIT_REFUSED, ("no Dask scheduler answers",)),
]


def _argv(template, paths) -> list[str]:
    return [a.format(**{k: str(v) for k, v in paths.items()}) for a in template]


@pytest.mark.parametrize("argv, code, words", CASES,
                         ids=[f"{c[1]}-{' '.join(c[0][:2])}-{i}" for i, c in enumerate(CASES)])
def test_sweep_error_paths_keep_to_the_table(argv, code, words, paths, capsys, monkeypatch):
    from gcs_cli import sweep
    monkeypatch.setattr(sweep, "SCHEDULER_TIMEOUT_S", 1.0)
    try:
        got = cli.main(_argv(argv, paths))
    except SystemExit as exc:
        got = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert got == code, err
    assert "Traceback" not in err
    last = lines[-1]
    assert last.startswith("gcs ") and all(w in last for w in words), last
