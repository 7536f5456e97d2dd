"""Acceptance: `gcs compare` flies one trial per law over the link (spawned plant + offboard in
lockstep, gcs_cli/compare.py) and prints one table; wrong input is one line and a non-zero exit
(gcs_cli/cli.py's rule). The table's numbers are the offboard's attitude-axis results
(docs/protocol.md, "Attitude tests"), checked against 002 Table 4's worst row only as bounds.
"""
from __future__ import annotations

import math
import subprocess
import sys

import pytest

from gcs_cli.compare import PAPER_002, TESTS, LawResult, table


def gcs(*args: str, timeout_s: float) -> subprocess.CompletedProcess:
    try:
        return subprocess.run([sys.executable, "-m", "gcs_cli.cli", *args], capture_output=True,
                              text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"gcs {args[:3]} did not finish within {timeout_s} s: {exc.stdout!r}",
                    pytrace=False)


def test_compare_att_step_two_laws_spawned(tmp_path):
    png = tmp_path / "step.png"
    run = gcs("compare", "--test", "att-step", "--controllers", "backstepping_002,smb_002",
              "--spawn", "--store", str(tmp_path / "store"), "--plot", str(png), timeout_s=120)
    assert run.returncode == 0, run.stderr[-3000:]
    lines = run.stdout.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("law "))
    assert "settle_R s" in lines[head] and "002 Table 4" in lines[head]
    rows = {line.split()[0]: line.split() for line in lines[head + 2:head + 4]}
    assert set(rows) == {"backstepping_002", "smb_002"}, lines
    settle = {law: float(cells[1]) for law, cells in rows.items()}
    assert all(0.0 < s < PAPER_002["backstepping_002"][0] for s in settle.values()), settle
    # 002's ordering: sliding-mode backstepping settles faster than the standard one
    assert settle["smb_002"] < settle["backstepping_002"], settle
    assert rows["smb_002"][-5:] == ["1.8", "/", "8", "/", "0.3"]    # 002 Table 4 beside
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args,words", [
    (("--controllers", "backstepping_002,no_such_law"), ("unknown controller", "no_such_law")),
    (("--controllers", "smc"), ("smc cannot fly att_step", "smb_pf_002")),
    (("--test", "circle"), ("unknown test", "att-step")),
    (("--axis", "sideways"), ("--axis",)),
])
def test_compare_wrong_input_is_one_line(tmp_path, args, words):
    run = gcs("compare", *args, "--spawn", "--store", str(tmp_path), timeout_s=60)
    assert run.returncode == 2 and run.stdout == ""   # usage (gcs_cli/args.py EXIT_CODES)
    err = run.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gcs compare: "), run.stderr
    assert all(w in err[0] for w in words), err


def test_table_marks_a_failed_law_and_missing_values():
    nan = math.nan
    rows = [LawResult("smb_002", {"SET_R": 0.75, "OVS_R": 0.0, "IAE_R": 0.05, "IAE_P": 0.0,
                                  "IAE_Y": 0.0, "EMAX_POS": 19.0, "EFFORT": 0.03,
                                  "CHAT": nan}, [], []),
            LawResult("smb_pf_002", {}, [], [], "the offboard refused")]
    text = table(TESTS["att-step"], rows, 0).splitlines()
    assert text[2].split()[:4] == ["smb_002", "0.75", "0.0", "0.050"]
    assert text[2].split()[8] == "-"                 # NaN chattering shown as '-'
    assert text[3].startswith("smb_pf_002") and text[3].endswith("FAILED: the offboard refused")
