"""`gcs mission FILE.toml`: fly a scripted mission end to end over MAVLink, step by step (the
standard steps as a MAVLink mission flown in Mission mode, the trajectories by the offboard;
gcs_cli/mission_flight.py). The other verbs: gcs_cli/mission_cli.py.

The file is validated first (gcs_cli/mission_file.py: keys, types, and each trajectory's
feasibility on the airframe, mavcore.model.trajectories.summarize); the flight is
gcs_cli/mission_flight.py. Without a vehicle on --connect (or with --spawn) a plant and an
offboard computer are started in lockstep (gcs_cli.spawn) and stopped afterwards; waits are in
sim time, so the mission runs faster than real time there. Prints progress lines and a summary
table; exit 1 when a step fails (the vehicle then lands in place).
"""
from __future__ import annotations

import argparse
from pathlib import Path

from gcs_cli.args import check_airframe
from gcs_cli.connection import GcsError, Vehicle, connect
from gcs_cli.mission_file import InfeasibleStepError, Mission, TrajectoryStep, load_mission
from gcs_cli.mission_flight import Flight, StepResult

MISSIONS_DIR = Path(__file__).with_name("missions")
CONNECT_PROBE_S = 3.0            # how long --connect is tried before falling back to --spawn


def summary_table(mission: Mission, results: list[StepResult]) -> list[str]:
    ok = sum(r.status == "ok" for r in results)
    lines = [f"mission {mission.info.name}: {ok}/{len(results)} steps ok "
             f"(sim {sum(r.sim_s for r in results):.1f} s, wall "
             f"{sum(r.wall_s for r in results):.1f} s)",
             f"  {'#':>2}  {'action':<10}  {'result':<7}  {'sim s':>6}  {'wall s':>6}  measured"]
    for r in results:
        lines.append(f"  {r.number:>2}  {r.action:<10}  {r.status:<7}  {r.sim_s:6.1f}  "
                     f"{r.wall_s:6.1f}  {r.measured}")
    return lines


def resolve_path(text: str) -> Path:
    """A path, or the name of a shipped mission (gcs_cli/missions/NAME.toml)."""
    path = Path(text)
    shipped = MISSIONS_DIR / f"{text.removesuffix('.toml')}.toml"
    return path if path.exists() or not shipped.exists() else shipped


def check_feasible(mission: Mission, airframe: str) -> None:
    """Refuse a trajectory step the airframe cannot fly (mavcore.model.trajectories.summarize);
    an unknown airframe is a UsageError (gcs_cli.args.check_airframe)."""
    from mavcore.model.trajectories import make_trajectory, summarize
    frame = check_airframe(airframe)
    for n, step in enumerate(mission.steps, 1):
        if isinstance(step, TrajectoryStep):
            verdict = summarize(make_trajectory(step.kind, dict(step.set)), frame)
            if not verdict.feasible:
                raise InfeasibleStepError(
                    f"{mission.path}: step {n} (trajectory): {verdict.verdict}; fix: slow the "
                    "reference down (set = {...}) before flying")


def cmd_mission(args) -> int:
    from offboard.params import LAW_NAMES
    mission = load_mission(resolve_path(args.file), LAW_NAMES)
    info = mission.info
    airframe = args.airframe or info.airframe or "x500"
    check_feasible(mission, airframe)
    print(f"mission {info.name}: {len(mission.steps)} steps from {mission.path}"
          + (f" - {info.description}" if info.description else ""), flush=True)
    vehicle = None
    if not args.spawn:
        try:
            vehicle = connect(args.connect, timeout_s=min(args.timeout, CONNECT_PROBE_S))
        except GcsError:
            print(f"no vehicle answered on {args.connect} within "
                  f"{min(args.timeout, CONNECT_PROBE_S):g} s: spawning one (--spawn)")
    if vehicle is not None:
        print(f"flying on vehicle sysid {vehicle.sysid} at {vehicle.url}")
        return _fly(vehicle, mission)
    from gcs_cli.spawn import spawned
    scenario, seed = args.scenario or info.scenario or "calm", \
        args.seed if args.seed is not None else info.seed
    print(f"spawning sitl-plant + offboard in lockstep (airframe {airframe}, scenario "
          f"{scenario}, seed {seed if seed is not None else '-'}); sim time runs faster than "
          "wall time: hold seconds and timeouts are sim seconds", flush=True)
    with spawned(airframe=airframe, scenario=scenario, seed=seed) as sim:
        print(f"  logs in {sim.log_dir}", flush=True)
        vehicle = connect(sim.gcs_url, timeout_s=10.0)
        try:
            return _fly(vehicle, mission)
        finally:
            vehicle.close()


def _fly(vehicle: Vehicle, mission: Mission) -> int:
    results = Flight(vehicle, mission, lambda line: print(line, flush=True)).run()
    print("\n".join(summary_table(mission, results)))
    failed = [r for r in results if r.status == "failed"]
    if failed:
        r = failed[0]
        raise GcsError(f"step {r.number} ({r.action}) failed: {r.measured}")
    return 0


def add_mission_command(subparsers, common_parent) -> argparse.ArgumentParser:
    """Register `gcs mission` (common_parent gives --connect and --timeout): `gcs mission FILE`
    (= `gcs mission fly FILE`) and the verbs of gcs_cli/mission_cli.py."""
    from gcs_cli.mission_cli import add_verbs
    shipped = ", ".join(sorted(p.stem for p in MISSIONS_DIR.glob("*.toml")))
    top = subparsers.add_parser(
        "mission", help="missions: fly a TOML mission end to end; upload, download, clear, "
                        "start, pause, resume, status, plot (.plan, .waypoints, TOML)",
        description="`gcs mission FILE.toml` flies a scripted mission end to end (its standard "
                    "steps as a MAVLink mission in Mission mode, its trajectories by the "
                    "offboard computer); the verbs work on a running vehicle's mission, fence "
                    "and rally lists (docs/missions.md).")
    msub = top.add_subparsers(dest="mission_command", required=True, metavar="ACTION")
    p = msub.add_parser(
        "fly", parents=[common_parent],
        help="fly a scripted mission (TOML) end to end: takeoff, goto, trajectory, hold, ... "
             "(the default action: `gcs mission FILE.toml`)",
        description="Fly a scripted mission end to end over MAVLink with progress lines and a "
                    "summary table. The whole file is checked (keys, types, trajectory "
                    "feasibility) before anything flies. The standard steps (takeoff, goto, "
                    "hold, land, rtl) are uploaded as a MAVLink mission the vehicle flies in "
                    "Mission mode; a trajectory step is flown by the offboard computer. Waits "
                    "are in the vehicle's sim time.",
        epilog=f"shipped missions (pass the name): {shipped or '-'}. Step keys: see "
               "gcs_cli/mission_file.py. Exit 0 when every step is ok, 1 when one fails (the "
               "vehicle then lands in place) or a trajectory is infeasible, 2 for a wrong file "
               "content or name (a param step's name is checked against the vehicle before "
               "anything arms), 3 when the file cannot be read (`gcs --help`).")
    p.add_argument("file", metavar="FILE.toml", help="mission file, or a shipped mission name")
    p.add_argument("--spawn", action="store_true",
                   help="start sitl-plant + offboard in lockstep on free ports and fly there "
                        f"(the default when nothing answers on --connect within "
                        f"{CONNECT_PROBE_S:g} s)")
    p.add_argument("--airframe", metavar="NAME", help="airframe for --spawn and the "
                   "feasibility check (default: the mission's, else x500)")
    p.add_argument("--scenario", metavar="NAME", help="environment scenario for --spawn "
                   "(default: the mission's, else calm)")
    p.add_argument("--seed", type=int, metavar="N", help="scenario seed for --spawn "
                   "(default: the mission's)")
    p.set_defaults(fn=cmd_mission)
    add_verbs(msub, common_parent)
    return top
