"""`gcs compare`: the same test flown by several control laws over the link, one table, one PNG.

For each controller one trial (a one-iteration campaign of gcs_cli/campaign.py: LOAD, take off,
START with the plant's sim reset, tlog of everything received, metrics in the store), with a
spawned plant + offboard in lockstep per controller (--spawn, gcs_cli/spawn.py) or one running
vehicle whose offboard LOADs each law in turn (--connect). Then one table of the offboard's
NAMED_VALUE_FLOAT results (docs/protocol.md: attitude-axis metrics SET_/OVS_/IAE_ R P Y, EFFORT,
CHAT; EMAX_POS, RMSE_POS) and one PNG of the responses from the tlogs (ATTITUDE at 50 Hz of sim
time for the attitude tests, LOCAL_POSITION_NED for the square).

Tests: att-step / att-sine (002 sec. 5, seed002 airframe, kinds of
mavcore/model/trajectories/attitude.py) and square (003 Table 2, seed003 airframe, case 1). Beside
ours, 002 Table 4 (settling 2.5 / 1.8 / 1.2 s, overshoot 15 / 8 / 3 %, IAE 0.45 / 0.30 / 0.15
for standard / sliding-mode backstepping / hybrid); 002 takes those three from different
channels (results-seed002.md), we measure all three on the stepped axis. 003 prints no numbers.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import NamedTuple

from gcs_cli.args import EXIT_USAGE, UsageError, check_airframe, exit_code
from gcs_cli.connection import DEFAULT_URL, OFFBOARD_COMPID, PLANT_COMPID, GcsError

AXES = ("roll", "pitch", "yaw")
LETTERS = "RPY"
# 002 Table 4: settling (s), overshoot (%), IAE per law
PAPER_002 = {"backstepping_002": (2.5, 15.0, 0.45), "smb_002": (1.8, 8.0, 0.30),
             "smb_pf_002": (1.2, 3.0, 0.15)}


class CompareTest(NamedTuple):
    kind: str                        # trajectory kind
    airframe: str
    scenario: str
    controllers: tuple[str, ...]     # default laws
    rate_hz: float                   # offboard control rate
    traj_set: dict                   # trajectory overrides
    paper: dict                      # law -> (settling s, overshoot %, IAE), where published
    payload: bool = False            # the laws carry a payload (seed 004, compare_payload.py)

    @property
    def attitude(self) -> bool:
        return self.kind.startswith("att_")


_LAWS_002 = ("backstepping_002", "smb_002", "smb_pf_002")
TESTS = {
    # 250 Hz as the harness (docs/controllers/results-seed002.md); calm air
    "att-step": CompareTest("att_step", "seed002", "calm", _LAWS_002, 250.0, {}, PAPER_002),
    "att-sine": CompareTest("att_sine", "seed002", "calm", _LAWS_002, 250.0, {}, {}),
    # 100 Hz, smooth profile, case 1 as docs/controllers/results-seed003.md
    "square": CompareTest("square", "seed003", "seed003_case1",
                          ("ab_abftsmc", "smc_003", "ibs_003", "stsmc_003"), 100.0,
                          {"profile": "smooth"}, {}),
    # 004's helix with its Delta_v and e_px(0) = 0.25 m (the scenario), 100 Hz; attitude mode
    # (the plant's cascade below the swing loop), where FTC is tuned to beat BSMC on every
    # axis (docs/controllers/results-seed004.md; --controllers ftc_004,bsmc_004: torque mode)
    "payload-helix": CompareTest("helix", "seed004", "seed004_helix",
                                 ("ftc_004_att", "bsmc_004_att"), 100.0, {}, {}, payload=True),
}


class LawResult(NamedTuple):
    controller: str
    metrics: dict          # NAMED_VALUE_FLOAT of 191 (name -> value)
    t_s: list              # reference time of the response samples (s)
    response: list         # attitude: angle of the tested axis (rad); square: (n, e, d) (m)
    failed: str = ""
    tlog_path: str = ""    # the trial's tlog


def check_controllers(test: CompareTest, names: list[str]) -> None:
    """GcsError (one line) for an unknown law or one that cannot fly the test."""
    from offboard.params import LAW_NAMES
    for n in names:
        if n not in LAW_NAMES:
            raise UsageError(f"unknown controller {n!r}; known: {', '.join(LAW_NAMES)}")
    if test.attitude:
        from offboard.controllers import attitude_laws
        able = attitude_laws()
        bad = [n for n in names if n not in able]
        if bad:
            raise UsageError(f"{', '.join(bad)} cannot fly {test.kind} (no attitude entry "
                             f"point); laws that can: {', '.join(able)}")
    if test.payload:
        from offboard.controllers import PayloadController, laws_implementing
        able = laws_implementing(PayloadController)
        bad = [n for n in names if n not in able]
        if bad:
            raise UsageError(f"{', '.join(bad)} cannot carry a payload; laws that can: "
                             f"{', '.join(able)}")


def _response(store, cid: int, test: CompareTest, axis: int) -> tuple[list, list, dict]:
    """(t_s, response, metrics) of the campaign's one iteration, from its tlog."""
    from gcs_cli.tlog import read_tlog
    it = store.iterations(cid)[0]
    metrics = {}
    for rec in read_tlog(it.tlog_path, "NAMED_VALUE_FLOAT"):
        if rec.msg.get_srcComponent() == OFFBOARD_COMPID:
            metrics[rec.msg.name] = rec.msg.value
    t0 = metrics.get("T_RUN0", it.sim_start_s)
    if test.attitude:
        rows = [(m.time_boot_ms / 1000.0 - t0, (m.roll, m.pitch, m.yaw)[axis])
                for m in (r.msg for r in read_tlog(it.tlog_path, "ATTITUDE"))
                if m.get_srcComponent() == PLANT_COMPID]
    else:
        from gcs_cli.plots import iteration_track
        tr = iteration_track(store.campaign(cid), it)
        rows = list(zip(tr.t_s.tolist(), tr.pos_ned_m.tolist()))
    rows = [r for r in rows if -0.5 <= r[0]]
    return [r[0] for r in rows], [r[1] for r in rows], metrics


def fly_all(test: CompareTest, controllers: list[str], axis: int, scenario: str,
            airframe: str, store, connect_url: str | None, spawn: bool) -> list[LawResult]:
    from gcs_cli import campaign
    out = []
    for law in controllers:
        spec = campaign.CampaignSpec(
            traj=test.kind, traj_set=test.traj_set,
            controller=law, iterations=1, scenario=scenario, airframe=airframe, reset="sim",
            rate_hz=test.rate_hz, name=f"compare {test.kind}: {law}")
        try:
            cid = campaign.run(spec, store, connect_url, spawn, out=sys.stderr)
        except GcsError as exc:
            if exit_code(exc) == EXIT_USAGE:   # a bad name: the same for every law
                raise
            out.append(LawResult(law, {}, [], [], str(exc)))
            continue
        t_s, response, metrics = _response(store, cid, test, axis)
        out.append(LawResult(law, metrics, t_s, response,
                             tlog_path=str(store.iterations(cid)[0].tlog_path)))
    return out


def _cell(v, fmt: str) -> str:
    return "-" if v is None or not math.isfinite(v) else format(v, fmt)


def table(test: CompareTest, results: list[LawResult], axis: int) -> str:
    """The comparison table (plain text, one row per law)."""
    if test.attitude:
        a = LETTERS[axis]
        others = [x for x in LETTERS if x != a]
        head = ["law", f"settle_{a} s", f"ovs_{a} %", f"IAE_{a} rad s",
                *(f"IAE_{x}" for x in others), "max pos m", "effort N m", "chat N m"]
        cols = [(f"SET_{a}", ".2f"), (f"OVS_{a}", ".1f"), (f"IAE_{a}", ".3f"),
                *((f"IAE_{x}", ".3f") for x in others), ("EMAX_POS", ".2f"),
                ("EFFORT", ".4f"), ("CHAT", ".2f")]
    else:
        head = ["law", "rmse pos m", "max pos m", "rmse att rad", "effort N m", "chat N m"]
        cols = [("RMSE_POS", ".4f"), ("EMAX_POS", ".4f"), ("RMSE_ATT", ".4f"),
                ("EFFORT", ".4f"), ("CHAT", ".3f")]
    if test.paper:
        head.append("002 Table 4 s / % / IAE")
    rows = []
    for r in results:
        cells = [r.controller] + [_cell(r.metrics.get(n), f) for n, f in cols]
        if test.paper:
            p = test.paper.get(r.controller)
            cells.append(f"{p[0]:g} / {p[1]:g} / {p[2]:g}" if p else "")
        if r.failed:
            cells = [r.controller] + ["-"] * (len(head) - 1) + [f"FAILED: {r.failed}"]
        rows.append(cells)
    widths = [max(len(x[i]) for x in [head] + rows) for i in range(len(head))]
    fmt = "  ".join(f"{{:>{w}}}" if i else f"{{:<{w}}}" for i, w in enumerate(widths))
    lines = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*r[:len(head)]) + ("  " + r[-1] if len(r) > len(head) else "")
              for r in rows]
    return "\n".join(lines)


def plot(test: CompareTest, results: list[LawResult], axis: int, out_path: Path,
         title: str) -> Path:
    """PNG of the responses: the tested angle (attitude tests) or north/east/up (square) against
    reference time, every law, with the reference dashed."""
    from matplotlib.figure import Figure
    from mavcore.model.trajectories import make_trajectory
    traj = make_trajectory(test.kind, test.traj_set)
    ts = [i * 0.01 for i in range(int(traj.duration_s * 100) + 1)]
    fig = Figure(figsize=(8.0, 4.5 if test.attitude else 7.0), dpi=110, layout="constrained")
    if test.attitude:
        axes = [fig.add_subplot()]
        axes[0].plot(ts, [traj.attitude(t, 1.0).euler_rad[axis] for t in ts], "k--",
                     label="reference")
        for r in results:
            if r.t_s:
                axes[0].plot(r.t_s, r.response, label=r.controller)
        axes[0].set_ylabel(f"{AXES[axis]} (rad)")
    else:
        axes = [fig.add_subplot(3, 1, i + 1) for i in range(3)]
        sign = (1.0, 1.0, -1.0)   # show up, not down
        for i, (ax, name) in enumerate(zip(axes, ("north (m)", "east (m)", "up (m)"))):
            ax.plot(ts, [sign[i] * traj.sample(t).pos_ned_m[i] for t in ts], "k--",
                    label="reference")
            for r in results:
                if r.t_s:
                    ax.plot(r.t_s, [sign[i] * p[i] for p in r.response], label=r.controller)
            ax.set_ylabel(name)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time since the reference's start (s, sim)")
    axes[0].legend(fontsize=8)
    axes[0].set_title(title, fontsize=9)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_path)
    return out_path


def _running(url: str, test: CompareTest, scenario: str | None,
             airframe: str | None) -> tuple[str, str]:
    """(scenario, airframe) the running plant flies, which every trial records; GcsError if
    --scenario / --airframe ask for others (campaign.flown). A note when they are not the
    test's own (the laws are tuned for those)."""
    from gcs_cli import campaign
    from gcs_cli.connection import connect
    vehicle = connect(url)
    try:
        info = campaign.sim_info(vehicle)
    finally:
        vehicle.close()
    spec = campaign.flown(campaign.CampaignSpec(scenario=scenario, airframe=airframe), info,
                          spawn=False)
    if (spec.airframe, spec.scenario) != (test.airframe, test.scenario):
        print(f"note: the running plant flies airframe {spec.airframe}, scenario "
              f"{spec.scenario}; the test's own are {test.airframe}, {test.scenario} "
              f"(--spawn flies those)", flush=True)
    return spec.scenario, spec.airframe


def _with_overrides(test: CompareTest, items: list[str], axis: int) -> CompareTest:
    """The test with --set KEY=VALUE trajectory overrides and the axis; GcsError if invalid."""
    from gcs_cli.args import parse_pairs
    from mavcore.model.trajectories import TrajectoryError, make_trajectory
    traj_set = {**test.traj_set, **({"axis": AXES[axis]} if test.attitude else {}),
                **parse_pairs(items, "--set")}
    try:
        make_trajectory(test.kind, traj_set)
    except TrajectoryError as exc:
        raise UsageError(str(exc)) from None
    return test._replace(traj_set=traj_set)


def cmd_compare(args) -> int:
    from gcs_cli.campaign_cli import _nothing_answers
    from gcs_cli.store import Store
    test = TESTS.get(args.test)
    if test is None:
        raise UsageError(f"unknown test {args.test!r}; tests: {', '.join(TESTS)}")
    if args.axis not in AXES:
        raise UsageError(f"--axis {args.axis!r}: one of {', '.join(AXES)}")
    axis = AXES.index(args.axis)
    names = [n.strip() for n in (args.controllers or ",".join(test.controllers)).split(",")
             if n.strip()]
    if not names:
        raise UsageError("--controllers: give at least one law, e.g. smb_002,smb_pf_002")
    check_controllers(test, names)
    scenario, airframe = args.scenario or test.scenario, args.airframe or test.airframe
    check_airframe(airframe)   # before anything is spawned
    explicit = args.connect != DEFAULT_URL
    if args.spawn and explicit:
        raise UsageError("--spawn and --connect exclude each other")
    spawn = args.spawn or (not explicit and _nothing_answers(DEFAULT_URL))
    if not spawn:
        scenario, airframe = _running(args.connect, test, args.scenario, args.airframe)
    test = _with_overrides(test, args.set, axis)
    store = Store.open(args.store)
    print(f"compare {args.test}{' ' + args.axis if test.attitude else ''}: "
          f"{', '.join(names)} on {airframe}, scenario {scenario}, "
          f"{'spawned in lockstep' if spawn else args.connect}", flush=True)
    wall0 = time.monotonic()
    results = fly_all(test, names, axis, scenario, airframe, store,
                      None if spawn else args.connect, spawn)
    print(f"\n{len(names)} trials in {time.monotonic() - wall0:.1f} s wall (store "
          f"{store.root})\n")
    out = Path(args.plot) if args.plot else Path(store.root) / "plots" / \
        f"compare-{args.test}-{time.strftime('%Y%m%d-%H%M%S')}.png"
    title = f"{args.test} on {airframe}, {scenario}"
    if test.payload:
        print(_payload_report(test, results, out, title))
    else:
        print(table(test, results, axis))
        print(f"\nplot: {plot(test, results, axis, out, title)}")
    failed = [r.controller for r in results if r.failed]
    if failed:
        raise GcsError(f"{', '.join(failed)} failed (reasons in the table)")
    return 0


def _payload_report(test: CompareTest, results: list[LawResult], out: Path, title: str) -> str:
    """004's table beside ours and the payload plot (gcs_cli/compare_payload.py)."""
    from gcs_cli import compare_payload as CP
    from mavcore.model.trajectories import make_trajectory
    from offboard.metrics import FUNNEL_004
    traj = make_trajectory(test.kind, test.traj_set)
    tracks = {r.controller: CP.track(r.tlog_path, r.metrics.get("T_RUN0", 0.0), traj.duration_s)
              for r in results if not r.failed and r.tlog_path}
    return (CP.table(results) + "\n\nplot: "
            + str(CP.plot(traj, results, tracks, out, title, FUNNEL_004)))


def add_compare_command(sub, common) -> None:
    from gcs_cli.store import add_store_argument
    p = sub.add_parser("compare", parents=[common], help="fly one test with several laws "
                       "over the link; one table (beside the paper) and one PNG",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--test", default="att-step", metavar="|".join(TESTS),
                   help="att-step (default), att-sine (seed 002), square (seed 003) or "
                        "payload-helix (seed 004: the cable-suspended payload)")
    p.add_argument("--controllers", metavar="A,B,C", help="laws (default: att-* "
                   + ",".join(_LAWS_002) + "; square " + ",".join(TESTS["square"].controllers)
                   + "; payload-helix " + ",".join(TESTS["payload-helix"].controllers) + ")")
    p.add_argument("--axis", default="roll", metavar="|".join(AXES),
                   help="attitude tests: the channel (default roll)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="trajectory parameter of the test's kind, e.g. duration_s=15 "
                        "(docs/trajectories.md), repeatable")
    p.add_argument("--scenario", metavar="NAME", help="plant scenario (default: the test's); "
                   "with --connect only a check: the running plant's is flown and recorded")
    p.add_argument("--airframe", metavar="NAME", help="airframe (default: the test's); with "
                   "--connect only a check, as --scenario")
    p.add_argument("--spawn", action="store_true", help="start plant + offboard in lockstep "
                   f"per law (default when nothing answers on {DEFAULT_URL})")
    p.add_argument("--plot", metavar="FILE.png", help="the responses' PNG (default in the "
                   "store's plots/)")
    add_store_argument(p)
    p.set_defaults(fn=cmd_compare, command="compare")
