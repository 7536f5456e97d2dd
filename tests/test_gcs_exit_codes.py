"""The one table of exit codes of `gcs` (gcs_cli/args.py EXIT_CODES, printed by `gcs --help`,
docs/user-guide.md "Exit codes"), kept by every subcommand's error paths; a closed output pipe
ends quietly; every file `--help` cites is in the repository.

Each error path runs through gcs_cli.cli.main, as the `gcs` command does (in-process: a
parse, a check, one line on stderr), except where a process is the point.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from gcs_cli import cli
from gcs_cli.args import EXIT_CODES, EXIT_FILES, EXIT_OUTPUT_CLOSED, EXIT_REFUSED, EXIT_USAGE
from gcs_cli.store import Store
from helpers.process import GCS, gcs
from helpers.store import build_campaign
from mavcore.spawn import free_udp_ports

ROOT = Path(__file__).resolve().parent.parent
RUN = ("trial", "run", "--traj", "circle", "--controller", "sm_ailc", "--iterations", "1",
       "--spawn", "--no-plots")
MISSION_HEAD = '[mission]\nname = "t"\n'
TAKEOFF = '[[step]]\naction = "takeoff"\naltitude_m = 2\n'


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> dict[str, Path]:
    """A store with one campaign, an empty directory, mission files, a plain file."""
    d = tmp_path_factory.mktemp("codes")
    with Store.open(d / "store") as s:
        build_campaign(s, iterations=2)
    (d / "bad_key.toml").write_text(MISSION_HEAD + TAKEOFF + "speed = 3\n")
    (d / "fast.toml").write_text(MISSION_HEAD + '[[step]]\naction = "trajectory"\n'
                                 'kind = "circle"\nset = { period_s = 0.5 }\n')
    (d / "land.toml").write_text(MISSION_HEAD + '[[step]]\naction = "land"\n')
    (d / "a_file").write_text("not a directory")
    return {"store": d / "store", "dir": d, "file": d / "a_file"}


# (argv with {store}/{dir}/{file} placeholders, exit code, words of the one error line)
CASES = [
    # 2: usage, a bad option, value or name; nothing flew
    (("plan", "circle", "--set", "radus_m=2"), EXIT_USAGE, ("did you mean 'radius_m'?",)),
    (("plan", "circle", "--set", "radius_m"), EXIT_USAGE, ("expected key=value",)),
    (("plan", "circle", "--airframe", "x5000"), EXIT_USAGE, ("did you mean 'x500'?",)),
    ((*RUN, "--set", "radius_m=big", "--store", "{dir}/r1"), EXIT_USAGE, ("not a number",)),
    ((*RUN, "--set", "radius_m", "--store", "{dir}/r2"), EXIT_USAGE, ("expected key=value",)),
    ((*RUN, "--gain", "SMC_LAM_POS=abc", "--store", "{dir}/r3"), EXIT_USAGE, ("not a number",)),
    ((*RUN, "--gain", "NO_SUCH_GAIN=1", "--store", "{dir}/r4"), EXIT_USAGE,
     ("unknown offboard parameter 'NO_SUCH_GAIN'",)),
    ((*RUN, "--iterations", "0", "--store", "{dir}/r5"), EXIT_USAGE, ("at least 1",)),
    ((*RUN, "--airframe", "seed03", "--store", "{dir}/r6"), EXIT_USAGE,
     ("--airframe seed03: no such airframe (did you mean 'seed003'?)",)),
    (("trial", "run", "--traj", "circle", "--controller", "nope"), EXIT_USAGE,
     ("--controller", "'nope'")),
    (("trial", "show", "999", "--store", "{store}"), EXIT_USAGE, ("no campaign 999",)),
    (("trial", "compare", "1", "999", "--store", "{store}"), EXIT_USAGE, ("no campaign 999",)),
    (("trial", "resume", "999", "--store", "{store}"), EXIT_USAGE, ("no campaign 999",)),
    (("trial", "resume", "1", "--store", "{store}"), EXIT_USAGE,
     ("campaign 1 is finished", "nothing to resume")),
    (("trial", "resume", "1", "--spawn", "--connect", "udpin:0.0.0.0:1", "--store", "{store}"),
     EXIT_USAGE, ("choose one",)),
    (("mission", "{dir}/bad_key.toml"), EXIT_USAGE, ("unknown key 'speed'",)),
    (("mission", "{dir}/land.toml", "--airframe", "x5000"), EXIT_USAGE,
     ("did you mean 'x500'?",)),
    (("compare", "--test", "circle", "--spawn", "--store", "{dir}/c1"), EXIT_USAGE,
     ("unknown test",)),
    (("compare", "--set", "radus_m=1", "--spawn", "--store", "{dir}/c2"), EXIT_USAGE,
     ("unknown parameter 'radus_m'",)),
    (("compare", "--airframe", "seed0002", "--spawn", "--store", "{dir}/c3"), EXIT_USAGE,
     ("did you mean 'seed002'?",)),
    (("mode", "offbord"), EXIT_USAGE, ("did you mean 'offboard'?",)),
    # 3: files, a file or the store cannot be read or written
    (("plan", "hover", "--csv", "{dir}/no/dir.csv"), EXIT_FILES, ("cannot write",)),
    (("plan", "hover", "--airframe", "{dir}/none.toml"), EXIT_FILES, ("no such airframe file",)),
    (("trial", "show", "1", "--store", "{dir}/nowhere"), EXIT_FILES, ("no trial store",)),
    (("trial", "list", "--store", "{file}"), EXIT_FILES, ("gcs trial list: no trial store",)),
    (("trial", "resume", "1", "--store", "{dir}/nowhere"), EXIT_FILES, ("no trial store",)),
    (("trial", "export", "1", "--store", "{store}", "--out", "{dir}/no/x.csv"), EXIT_FILES,
     ("cannot write",)),
    (("trial", "show", "1", "--store", "{store}", "--plot", "--out-dir", "{file}/plots"),
     EXIT_FILES, ("cannot write",)),
    (("trial", "compare", "1", "--store", "{store}", "--out", "{file}/x.png"), EXIT_FILES,
     ("cannot write",)),
    (("mission", "{dir}/missing.toml"), EXIT_FILES, ("no such mission file",)),
    ((*RUN, "--store", "{file}"), EXIT_FILES, ("cannot open the trial store",)),
    # gcs fly / orbit: refused before connecting (no vehicle on the default port is needed)
    (("fly",), EXIT_USAGE, ("stdin is not a terminal", "fix: run it in a terminal")),
    (("fly", "--mode", "sideways"), EXIT_USAGE, ("invalid choice: 'sideways'",)),
    (("orbit", "--radius", "0"), EXIT_USAGE, ("--radius 0: give a radius in metres",)),
    (("orbit", "--radius", "nan"), EXIT_USAGE, ("give a radius in metres",)),
    (("orbit",), EXIT_USAGE, ("--radius",)),
    (("follow", "--speed", "fast"), EXIT_USAGE, ("invalid float value: 'fast'",)),
    # 1: the vehicle, the flight or the plan said no
    (("plan", "circle", "--set", "radius_m=2", "--set", "period_s=3", "--airframe", "seed000"),
     EXIT_REFUSED, ("infeasible on seed000", "tilt 41.8 deg")),
    (("plan", "square", "--set", "profile=step"), EXIT_REFUSED, ("steps", "cannot bound")),
    ((*RUN, "--set", "period_s=1", "--store", "{dir}/r7"), EXIT_REFUSED,
     ("refusing to fly: infeasible on x500",)),
    (("mission", "{dir}/fast.toml"), EXIT_REFUSED, ("step 1 (trajectory): infeasible",)),
]


def _argv(template, paths) -> list[str]:
    return [a.format(**{k: str(v) for k, v in paths.items()}) for a in template]


@pytest.mark.parametrize("argv, code, words", CASES,
                         ids=[f"{c[1]}-{' '.join(c[0][:2])}-{i}" for i, c in enumerate(CASES)])
def test_error_paths_keep_to_the_table(argv, code, words, paths, capsys):
    try:
        got = cli.main(_argv(argv, paths))
    except SystemExit as exc:   # argparse's own usage error
        got = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert got == code, err
    assert "Traceback" not in err
    last = lines[-1]   # argparse prints its usage line first
    assert last.startswith("gcs ") and all(w in last for w in words), last
    if not last.startswith(("usage:", "gcs: error", "gcs trial run: error")) and \
            ": error:" not in last:
        assert len(lines) == 1, err   # ours: one line


def test_no_vehicle_is_1_for_actions_and_parameters():
    port = free_udp_ports(1)[0]
    url = f"udpin:127.0.0.1:{port}"
    for args in (("arm", "--connect", url, "--timeout", 0.5),
                 ("param", "get", "MIS_TAKEOFF_ALT", "--connect", url, "--timeout", 0.5)):
        out = gcs(*args, timeout_s=30.0)
        assert out.returncode == EXIT_REFUSED, out.stderr
        assert "no vehicle heartbeat" in out.stderr and "Traceback" not in out.stderr


def test_a_scenario_the_plant_refuses_gives_its_reason_and_exit_2(tmp_path, capsys):
    """The plant checks a scenario name (gcs_cli may not import sitl_plant); the GCS shows the
    plant's own one-line reason, and its exit code 2 stays a usage error."""
    code = cli.main([*RUN, "--scenario", "seed003_cas2", "--store", str(tmp_path / "s")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_USAGE and len(err) == 1, err
    assert "could not start sitl-plant + offboard: sitl-plant exited with code 2 before " \
           "ready: unknown scenario 'seed003_cas2'; did you mean 'seed003_case2'? shipped ones " \
           "are" in err[0]


def test_an_unknown_parameter_name_is_2_with_a_did_you_mean(sitl_plant):
    out = gcs("param", "get", "MPC_XY_CRUIS", "--connect", sitl_plant.gcs_url, timeout_s=30.0)
    assert out.returncode == EXIT_USAGE, out.stderr
    assert "MPC_XY_CRUIS: no such parameter on the plant (compid 1) (did you mean " \
           "'MPC_XY_CRUISE'?)" in out.stderr
    bad = gcs("param", "set", "MIS_TAKEOFF_ALT", "high", "--connect", sitl_plant.gcs_url,
              timeout_s=30.0)
    assert bad.returncode == EXIT_USAGE and "is a number; got 'high'" in bad.stderr, bad.stderr


def test_help_prints_the_table_and_the_guide_has_it():
    text = cli.build_parser().format_help()
    guide = (ROOT / "docs" / "user-guide.md").read_text()
    for code, _ in EXIT_CODES:
        assert re.search(rf"^\s+{code}\s+\S", text, re.M), text
        assert re.search(rf"^\| {code} \|", guide, re.M), f"exit code {code} not in the guide"


def _helps() -> dict[str, str]:
    out = {}

    def walk(parser: argparse.ArgumentParser, name: str) -> None:
        out[name] = parser.format_help()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub, p in action.choices.items():
                    walk(p, f"{name} {sub}")
    walk(cli.build_parser(), "gcs")
    return out


def test_every_file_a_help_text_cites_is_in_the_repository():
    """`gcs plan --help` once cited results-seed002.md, which is docs/controllers/...: every
    path of a document or module in any --help is one a reader can open from the root."""
    cited = {}
    for name, text in _helps().items():
        for path in re.findall(r"[\w./-]+\.(?:md|py|txt|toml)\b", text):
            if not Path(path).stem.isupper():      # FILE.toml: a metavar
                cited.setdefault(path, name)
    assert "docs/controllers/results-seed002.md" in cited and "docs/user-guide.md" in cited
    missing = {p: n for p, n in cited.items() if not (ROOT / p).is_file()}
    assert not missing, missing


@pytest.mark.parametrize("argv", [
    [*GCS, "trial", "list", "--store", "{store}"],
    [*GCS, "plan", "lemniscate"],
    [sys.executable, "-m", "offboard.cli", "--list-params"],
], ids=["gcs trial list", "gcs plan", "offboard --list-params"])
def test_a_closed_output_pipe_ends_quietly(argv, paths):
    """`... | head`: the reader has gone (its end of the pipe closed before we write); no
    BrokenPipeError traceback, and 141 as a Unix tool ended by SIGPIPE."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(_argv(argv, paths), stdout=write_end, stderr=subprocess.PIPE,
                              text=True, timeout=60)
    finally:
        os.close(write_end)
    assert proc.returncode == EXIT_OUTPUT_CLOSED, proc.stderr
    assert proc.stderr == ""
