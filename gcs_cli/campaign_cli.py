"""`gcs trial run` and `gcs demo`: campaign options, the result table, the plots."""
from __future__ import annotations

import dataclasses
import math
import sys
import time

from gcs_cli.args import UsageError, check_airframe, parse_pairs
from gcs_cli.connection import DEFAULT_URL, GcsError, add_signing_argument

# seed 000 Table 4 (position RMSE, m) at iterations 0, 3, 7
PAPER_000 = {0: 0.25, 3: 0.08, 7: 0.02}
TABLE_COLUMNS = (("RMSE_POS", "rmse m"), ("RMSE_ATT", "att rad"), ("EMAX_POS", "max m"),
                 ("ISE", "ISE m2s"), ("IAE", "IAE ms"), ("T_SETTLE", "settle s"),
                 ("VIOL", "viol"), ("SAT", "sat"))


def _nothing_answers(url: str) -> bool:
    from gcs_cli.connection import connect
    try:
        connect(url, timeout_s=1.5).close()
        return False
    except GcsError:
        return True


def result_table(store, cid: int, paper: dict[int, float] | None = None) -> str:
    rows = store.iterations(cid)
    head = ["k"] + [h for _, h in TABLE_COLUMNS] + (["paper rmse"] if paper else [])
    lines = []
    for it in rows:
        m = it.metrics
        cells = [str(it.k)] + [("-" if not math.isfinite(m.get(n, math.nan)) else
                                f"{m[n]:.3f}" if n not in ("VIOL", "SAT") else f"{m[n]:.0f}")
                               for n, _ in TABLE_COLUMNS]
        if paper:
            cells.append(f"{paper[it.k]:.2f}" if it.k in paper else "")
        if it.status != "done":
            cells.append(it.status)
        lines.append(cells)
    widths = [max(len(r[i]) if i < len(r) else 0 for r in [head] + lines)
              for i in range(len(head))]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    out = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    out += [fmt.format(*(r + [""] * (len(head) - len(r)))[:len(head)]) +
            ("  " + r[-1] if len(r) > len(head) else "") for r in lines]
    return "\n".join(out)


def _spec_from_args(args):
    """The campaign the options ask for, checked (UsageError, exit 2, before anything starts);
    trajectory overrides in their fields' types, as the store records them."""
    from gcs_cli.campaign import CampaignSpec
    from mavcore.model.trajectories import TrajectoryError, typed_overrides
    gains = {}
    for k, v in parse_pairs(args.gain, "--gain", example="SMC_LAM_POS=3").items():
        try:
            gains[k.upper()] = float(v)
        except ValueError:
            raise UsageError(f"--gain {k}={v}: {v!r} is not a number, e.g. --gain "
                             f"{k.upper()}=3") from None
    try:
        traj_set = typed_overrides(args.traj, parse_pairs(args.set, "--set"))
    except TrajectoryError as exc:
        raise UsageError(str(exc)) from None
    spec = CampaignSpec(traj=args.traj, traj_set=traj_set,
                        controller=args.controller, gains=gains, iterations=args.iterations,
                        scenario=args.scenario, seed=args.seed, airframe=args.airframe,
                        reset=args.reset, rate_hz=args.rate_hz, name=args.name or "")
    try:
        spec.validate()
    except GcsError as exc:   # every check of validate() is about the options
        raise UsageError(str(exc)) from None
    return spec


def check_feasible(spec, fly_anyway: bool = False) -> str:
    """The planner's check (`gcs plan`: mavcore.model.trajectories.summarize) of the reference
    on the campaign's airframe, before anything is spawned or flown. Feasible: ''. Otherwise
    GcsError with the planner's reason (exit 1), or with fly_anyway a warning on stderr, which
    is returned for the campaign's note."""
    from mavcore.model.trajectories import summarize
    summary = summarize(spec.trajectory(), check_airframe(spec.airframe))
    if summary.feasible:
        return ""
    if not fly_anyway:
        sets = "".join(f" --set {k}={v:g}" if isinstance(v, float) else f" --set {k}={v}"
                       for k, v in spec.traj_set.items())
        raise GcsError(f"refusing to fly: {summary.verdict}. Fix: a slower reference (--set; "
                       f"`gcs plan {spec.traj}{sets} --airframe {spec.airframe}` shows its "
                       "peaks), or --fly-infeasible to fly it anyway")
    print(f"warning: flying anyway (--fly-infeasible): {summary.verdict}", file=sys.stderr)
    return f"flown although the planner said: {summary.verdict}"


def run_and_report(spec, args, paper=None, check=None) -> int:
    from gcs_cli import campaign
    from gcs_cli.store import Store
    store = Store.open(args.store)
    spawn = args.spawn or (args.connect is None and _nothing_answers(DEFAULT_URL))
    if spawn and not args.spawn:
        print(f"nothing answers on {DEFAULT_URL}: spawning plant + offboard (--spawn)")
    t0 = time.monotonic()
    # with --connect campaign.run says which the running plant flies (and checks the flags)
    flies = (f"scenario {spec.scenario or 'calm'}, airframe {spec.airframe or 'x500'}" if spawn
             else "the running plant's scenario and airframe")
    print(f"campaign: {spec.controller} on {spec.traj}, {spec.iterations} iterations, {flies}, "
          f"reset {spec.reset}")
    cid = campaign.run(spec, store, None if spawn else (args.connect or DEFAULT_URL), spawn,
                       check=check)
    return report(store, cid, args, t0, paper)


def report(store, cid: int, args, t0: float, paper=None) -> int:
    """The finished campaign's table and plots (`gcs trial run`, `gcs demo`, `gcs trial
    resume`)."""
    from gcs_cli.plots import plot_campaign
    print(f"\ncampaign {cid} done in {time.monotonic() - t0:.1f} s wall "
          f"(store {store.root})\n")
    print(result_table(store, cid, paper))
    if not args.no_plots:
        paths = plot_campaign(store, cid, args.plots, paper="000" if paper else None,
                              skip_missing=True)
        if paths:
            print(f"\nplots: {paths[0].parent}  ({len(paths)} PNG files)")
    return 0


def cmd_trial_run(args) -> int:
    from gcs_cli.campaign import DEFAULT_AIRFRAME
    spec = _spec_from_args(args)

    def check(s) -> str:
        return check_feasible(s, args.fly_infeasible)
    if spec.airframe is not None or args.spawn:   # the airframe is known: before anything starts
        spec.note = check(dataclasses.replace(spec,
                                              airframe=spec.airframe or DEFAULT_AIRFRAME))
        return run_and_report(spec, args)
    return run_and_report(spec, args, check=check)   # once it is known (--connect: the plant's)


def cmd_demo(args) -> int:
    from gcs_cli.campaign import CampaignSpec
    from offboard.controllers.sm_ailc import SEED000_AILC
    from offboard.params import law_param_names
    names = law_param_names("sm_ailc")
    gains = {names[k]: float(v) for k, v in SEED000_AILC.items() if k in names}
    spec = CampaignSpec(traj="lemniscate", controller="sm_ailc", gains=gains, iterations=8,
                        scenario="seed000_lemniscate_feasible", seed=0, airframe="seed000",
                        reset="sim", rate_hz=100.0, name="demo: seed 000 SM-AILC")
    check_feasible(spec)
    print("gcs demo: seed 000 lemniscate (about a 2 m base altitude) with SM-AILC, 8 iterations,"
          "\n  plant + offboard spawned in lockstep. Scenario seed000_lemniscate_feasible: the "
          "paper's\n  disturbance torques exceed this airframe's actuators 9-18x, so they are "
          "scaled to half\n  the available torque (docs/controllers/results-seed000.md).")
    args.spawn, args.connect = True, None
    code = run_and_report(spec, args, paper=PAPER_000)
    if code == 0:
        print("The paper's later iterations (0.02 m at k = 7) assume unlimited actuators:"
              " flying this\n  reference exactly needs more rotor thrust than the seed000 motors"
              " have (3.5 s of each\n  trial) and reversed thrust (0.7 s). docs/controllers/"
              "results-seed000.md has the\n  feasibility table and the ideal-actuator runs"
              " (airframe seed000_ideal).")
    return code


def output_options(p) -> None:
    """--store, --plots, --no-plots: where a campaign command writes."""
    from gcs_cli.store import add_store_argument
    add_store_argument(p)
    p.add_argument("--plots", metavar="DIR", help="write the PNG plots here (default: the "
                   "store's plots/<campaign>/)")
    p.add_argument("--no-plots", action="store_true", help="skip the plots")


def add_campaign_commands(sub, trial_sub, common) -> None:
    from gcs_cli.resume import add_resume_command
    from offboard.params import KIND_NAMES, LAW_NAMES

    p = trial_sub.add_parser("run", help="fly an ILC campaign over the link",
                             description="Fly N iterations of a trajectory with a controller, "
                             "bring the vehicle to the start state before each, store metrics, "
                             "tlogs and learner snapshots, print a table and write plots.")
    p.add_argument("--traj", required=True, choices=KIND_NAMES, help="trajectory kind")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="trajectory parameter (see `gcs plan --help`), repeatable")
    p.add_argument("--controller", required=True, choices=LAW_NAMES, help="control law")
    p.add_argument("--gain", action="append", default=[], metavar="PARAM=VALUE",
                   help="offboard gain parameter, e.g. SMC_LAM_POS=3 (`offboard --list-params`)")
    p.add_argument("--iterations", type=int, default=5, metavar="N", help="iterations (5)")
    p.add_argument("--scenario", metavar="NAME|FILE",
                   help="plant scenario when spawning (default calm); with --connect only a "
                        "check: the running plant's is flown and recorded")
    p.add_argument("--seed", type=int, help="scenario seed when spawning (with --connect: a "
                                            "check, as --scenario)")
    p.add_argument("--airframe", help="airframe when spawning (default x500); with --connect "
                                      "only a check, as --scenario")
    p.add_argument("--reset", choices=("fly-back", "sim"), default="sim",
                   help="start state before each iteration: fly back and settle, or the "
                        "plant's reset command (default sim)")
    p.add_argument("--rate-hz", type=float, default=100.0, help="control rate (100)")
    p.add_argument("--name", help="a name for the campaign")
    p.add_argument("--fly-infeasible", action="store_true",
                   help="fly a reference the planner finds infeasible on the airframe (`gcs "
                        "plan`), with a warning kept in the campaign's note; without it such "
                        "a campaign is refused before anything starts")
    p.add_argument("--spawn", action="store_true",
                   help="start plant + offboard in lockstep on free ports (default when "
                        f"nothing answers on {DEFAULT_URL})")
    p.add_argument("--connect", metavar="URL",
                   help="use processes already running, e.g. udpin:0.0.0.0:14550")
    add_signing_argument(p)
    output_options(p)
    p.set_defaults(fn=cmd_trial_run, command="trial run")
    add_resume_command(trial_sub, output_options)

    p = sub.add_parser("demo", help="the main job: seed 000 SM-AILC campaign, 8 iterations, "
                       "spawned in lockstep, table beside the paper, plots",
                       description="Runs with embedded defaults and no arguments.")
    output_options(p)
    p.set_defaults(fn=cmd_demo)
