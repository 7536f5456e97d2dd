"""Seed 004's laws over the link with real processes (spawned plant + offboard in lockstep):
`gcs compare --test payload-helix` flies FTC and BSMC on 004's helix and FTC is better on every
axis, read from the store the comparison writes; `gcs trial run` with ftc_ilc_004 learns the
payload's trajectory over three iterations. The laws on the pure harness:
tests/test_payload_harness.py (docs/controllers/results-seed004.md)."""
from __future__ import annotations

import pytest

from gcs_cli.compare import TESTS
from gcs_cli.store import Store
from helpers.process import gcs

AXES = ("N", "E", "D")


def _campaigns(store) -> dict[str, list[dict]]:
    """controller -> the metrics of its campaign's finished iterations, from the store."""
    st = Store.open(store, create=False)
    try:
        return {c.controller: [it.metrics for it in st.iterations(c.id) if it.status == "done"]
                for c in st.campaigns()}
    finally:
        st.close()


@pytest.mark.parametrize("laws", [None, ("ftc_004", "bsmc_004")], ids=["attitude", "torque"])
def test_compare_payload_helix_ftc_beats_bsmc_on_every_axis(tmp_path, laws):
    """004's comparison over the link on its whole 25 s helix, as 004's table (no --set
    duration_s: about 10 s wall on a quiet machine), in attitude mode (the test's default laws,
    ftc_004_att and bsmc_004_att; measured: ISE x 1e-3 FTC 37.3 / 0.2 / 0.6 against BSMC
    46.9 / 1.1 / 1.0) and in torque mode (ftc_004 and bsmc_004, the whole cascade offboard;
    measured: see docs/controllers/results-seed004.md): FTC's ISE below BSMC's on x, y and z
    and its funnel excess no larger, the table printing both with 004's rows beside them. (On a
    machine loaded by other work BSMC's trial can fail with "plant telemetry lost":
    docs/controllers/results-seed004.md.)"""
    store, png = tmp_path / "store", tmp_path / "payload.png"
    extra = ("--controllers", ",".join(laws)) if laws else ()
    run = gcs("compare", "--test", "payload-helix", *extra, "--spawn", "--store", store,
              "--plot", png, timeout_s=240)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    ftc, bsmc = laws or TESTS["payload-helix"].controllers
    assert ftc.startswith("ftc") and bsmc.startswith("bsmc")
    lines = run.stdout.splitlines()
    assert any(line.startswith(ftc + " ") for line in lines), run.stdout
    assert any(line.startswith(bsmc + " ") for line in lines), run.stdout
    m = _campaigns(store)
    (mf,), (mb,) = m[ftc], m[bsmc]
    ise_f = [mf[f"PISE_{a}"] for a in AXES]
    ise_b = [mb[f"PISE_{a}"] for a in AXES]
    print("ISE x 1e-3 FTC", [round(v * 1e3, 2) for v in ise_f], "BSMC",
          [round(v * 1e3, 2) for v in ise_b])
    assert all(f < b for f, b in zip(ise_f, ise_b)), (ise_f, ise_b)
    assert mf["PVIOL"] <= mb["PVIOL"], (mf["PVIOL"], mb["PVIOL"])
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ftc_ilc_004_learns_the_payload_helix_over_three_trials(tmp_path):
    """Three iterations of `gcs trial run` on seed004 / seed004_helix (10 s of the helix, each
    from the same reset with e_px(0) = 0.25 m): the learner's feed-forward lowers the payload's
    summed ISE from the first iteration to the third (measured here: 37.8 -> 36.8 -> 36.2
    x 1e-3 m^2 s; about 20 s wall)."""
    store = tmp_path / "store"
    run = gcs("trial", "run", "--traj", "helix", "--set", "duration_s=10", "--controller",
              "ftc_ilc_004", "--airframe", "seed004", "--scenario", "seed004_helix", "--spawn",
              "--no-plots", "--iterations", 3, "--store", store, timeout_s=240)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    its = _campaigns(store)["ftc_ilc_004"]
    assert len(its) == 3, its
    ise = [sum(it[f"PISE_{a}"] for a in AXES) for it in its]
    print("summed ISE per iteration (m^2 s):", ise)
    assert ise[2] < ise[0], ise
