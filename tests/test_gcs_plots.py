"""Campaign plots (gcs_cli/plots.py) from a real store and real tlogs of LOCAL_POSITION_NED
messages following a lemniscate (tests/helpers/store.py: build_campaign)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.image import imread

from gcs_cli.connection import GcsError
from gcs_cli.plots import PAPERS, iteration_track, plot_campaign, plot_compare
from gcs_cli.store import Store
from helpers.store import build_campaign, config

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def assert_png_drawn(path):
    assert path.read_bytes()[:8] == PNG_MAGIC
    img = imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert np.std(img[..., :3]) > 0.05   # not a blank canvas


@pytest.fixture
def store(tmp_path):
    with Store.open(tmp_path / "store") as s:
        yield s


def test_track_time_base_matches_the_reported_rmse(store):
    """t = time_boot_ms / 1000 - sim_start_s: with that time base the error against the
    reference reproduces the RMSE of the displacement that built the tlog."""
    cid = build_campaign(store, iterations=2)
    c = store.campaign(cid)
    for it in store.iterations(cid):
        tr = iteration_track(c, it)
        assert tr.t_s[0] == pytest.approx(0.0) and tr.t_s[-1] == pytest.approx(4.0)
        rmse = math.sqrt(float(np.mean(tr.err_m ** 2)))
        assert rmse == pytest.approx(it.metrics["RMSE_POS"], rel=1e-4)


def test_plot_campaign_writes_every_figure(store, tmp_path):
    cid = build_campaign(store, iterations=3)
    paths = plot_campaign(store, cid, paper="000")
    assert [p.name for p in paths] == ["path3d_k0.png", "path3d_k1.png", "path3d_k2.png",
                                       "error.png", "rmse.png"]
    assert all(p.parent == store.root / "plots" / str(cid) for p in paths)
    for p in paths:
        assert_png_drawn(p)
    out = plot_campaign(store, cid, tmp_path / "elsewhere", paper=PAPERS["000"])
    assert {p.parent for p in out} == {tmp_path / "elsewhere"}


def test_missing_tlog_names_the_fix(store):
    cid = build_campaign(store, iterations=3)
    store.iterations(cid)[1].tlog_path.unlink()
    with pytest.raises(GcsError, match="tlog missing for k=1 .*--skip-missing"):
        plot_campaign(store, cid)
    paths = plot_campaign(store, cid, skip_missing=True)
    assert [p.name for p in paths] == ["path3d_k0.png", "path3d_k2.png", "error.png",
                                       "rmse.png"]


def test_campaign_without_done_iterations_or_start_time(store):
    cid = store.create_campaign(config())
    iid = store.begin_iteration(cid, 0, 1.0)
    store.fail_iteration(iid, "no telemetry")
    with pytest.raises(GcsError, match="no done iteration to plot \\(statuses: failed\\)"):
        plot_campaign(store, cid)
    with pytest.raises(GcsError, match="none of campaigns 1 has a done iteration with RMSE_POS"):
        plot_compare(store, [cid], store.root / "c.png")
    iid = store.begin_iteration(cid, 1, math.nan)   # start time never reported
    store.finish_iteration(iid, {"RMSE_POS": 0.1}, store.tlog_path(cid, 1), None, math.nan)
    store.tlog_path(cid, 1).write_bytes(b"")
    with pytest.raises(GcsError, match="T_RUN0"):
        plot_campaign(store, cid)
    with pytest.raises(GcsError, match="no paper values 'xyz'; known: 000"):
        plot_compare(store, [cid], store.root / "c.png", paper="xyz")


def test_plot_compare(store, tmp_path):
    a = build_campaign(store, iterations=3)
    b = build_campaign(store, iterations=2, errors_m=[0.3, 0.2], controller="pd_ilc")
    out = plot_compare(store, [a, b], tmp_path / "sub" / "cmp.png", paper="000")
    assert out == tmp_path / "sub" / "cmp.png"
    assert_png_drawn(out)
    with pytest.raises(GcsError, match="no campaign 99"):
        plot_compare(store, [a, 99], tmp_path / "x.png")
