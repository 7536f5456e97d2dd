"""ILC campaigns over the link: iteration after iteration, metrics, tlogs, learner snapshots.

For each iteration the GCS tells the offboard computer (compid 191, docs/protocol.md) to START
iteration k from the start state (fly back and settle, or the plant's sim reset), records every
message it receives meanwhile in the iteration's .tlog, collects the NAMED_VALUE_FLOAT metrics,
and commits the iteration to the store in one transaction, with the vehicle's flight log it was
flown in (`flight_log`: the .ulg of a spawned plant, or the file's mftp:// URI on a connected
vehicle; gcs_cli/store.py says why it is not copied). With --spawn (the default when
nothing answers) it starts plant and offboard in lockstep itself and stops them afterwards.

The store records what the vehicle says it flies (airframe, scenario, seed: wire.CMD_SIM_INFO),
not what was asked for: with --connect the running plant's own are flown, and an --airframe,
--scenario or --seed that differs from them is refused before anything moves. On a plant a
person started in paced lockstep the campaign asks for full speed (SIM_SPEED_FAC 0) and puts
the person's value back at the end, also after an error or Ctrl-C.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from gcs_cli import action, param
from gcs_cli.args import UsageError
from gcs_cli.crash import LinkWatch, ProcessDied, SpawnWatch
from gcs_cli.store_schema import ABORTED
from gcs_cli.connection import (OFFBOARD_COMPID, PLANT_COMPID, GcsError, Vehicle, connect,
                                mavlink)
from offboard import params as P
from mavcore.model.trajectories import TrajectoryError, make_trajectory
from mavcore.px4_mode import Mode
from mavcore.wire import (ACT_ABORT, ACT_LOAD, CMD_SIM_INFO, CMD_TRIAL, PAYLOAD_COMPID,
                          parse_sim_info)
# the trial protocol's ground side: START, its answers, the results (gcs_cli/trial_client.py)
from gcs_cli.trial_client import STREAMED, Progress, fly_iteration

RESET_MODES = {"fly-back": 1, "sim": 2, "now": 0}
DEFAULT_AIRFRAME, DEFAULT_SCENARIO = "x500", "calm"   # the plant's own defaults
NOT_ARMED = "vehicle not armed"      # the offboard's refusal of a START (offboard/trial.py)
SPEED_PARAM = "SIM_SPEED_FAC"     # the plant's lockstep pacing (0: as fast as the peer)
UNKNOWN = "unknown"               # recorded for a vehicle that does not say what it simulates
RECORD_RATE_HZ = 50.0     # LOCAL_POSITION_NED and ATTITUDE on the GCS link, in sim time
NOT_METRICS = frozenset({"ITER", "T_RUN0"})   # NAMED_VALUE_FLOATs of 191 that are bookkeeping


@dataclass
class CampaignSpec:
    """Everything a campaign is run from (stored with it as its full configuration)."""

    traj: str = "lemniscate"
    traj_set: dict[str, str] = field(default_factory=dict)
    controller: str = "sm_ailc"
    gains: dict[str, float] = field(default_factory=dict)   # offboard parameter -> value
    iterations: int = 8
    # None: not chosen (DEFAULT_SCENARIO / DEFAULT_AIRFRAME when spawning; the running plant's
    # with --connect); run() fills in what the vehicle says it flies
    scenario: str | None = None
    seed: int | None = None
    airframe: str | None = None
    reset: str = "sim"
    rate_hz: float = 100.0
    name: str = ""
    note: str = ""      # for a person, kept with the campaign (e.g. flown although infeasible)

    def validate(self) -> None:
        if self.controller not in P.LAW_NAMES:
            raise GcsError(f"unknown controller {self.controller!r}; known: "
                           f"{', '.join(P.LAW_NAMES)}")
        if self.reset not in RESET_MODES:
            raise GcsError(f"--reset must be one of {', '.join(RESET_MODES)}")
        if self.iterations < 1:
            raise GcsError("--iterations must be at least 1")
        try:
            self.trajectory()
        except TrajectoryError as exc:
            raise GcsError(str(exc)) from None
        names = {p.name for p in P.OFFBOARD_PARAMS}
        for g in self.gains:
            if g not in names:
                raise GcsError(f"unknown offboard parameter {g!r} in --gain; see "
                               "`offboard --list-params`")

    def trajectory(self):
        return make_trajectory(self.traj, self.traj_set)


def sim_info(vehicle: Vehicle) -> dict | None:
    """What the vehicle says it simulates (wire.CMD_SIM_INFO): {"airframe": str, "scenario":
    str, "seed": int | None, "lockstep": bool}; None for a vehicle that does not answer it
    (PX4 itself, or a plant of another build). An ACCEPTED whose text was lost on the way (a
    lossy link) is asked again, up to three times."""
    for _ in range(3):
        if vehicle.command(CMD_SIM_INFO) != mavlink.MAV_RESULT_ACCEPTED:
            return None
        texts = [t for c, t in vehicle.command_texts if c == PLANT_COMPID]
        if not texts:    # the text comes before the ack, but give a reordered datagram a moment
            texts = [vehicle.recv_text(0.3, lambda m: m.get_srcComponent() == PLANT_COMPID)]
        for text in reversed(texts):
            info = parse_sim_info(text)
            if info is not None:
                seed = info["seed"]
                return {"airframe": info["airframe"], "scenario": info["scenario"],
                        "seed": int(seed) if seed.lstrip("-").isdigit() else None,
                        "lockstep": info["lockstep"] == "1"}
    return None


def _name(text: str) -> str:
    """A shipped name as given, or a file's stem (seed003 == .../seed003.toml)."""
    return Path(text).stem if text.endswith(".toml") else text


def flown(spec: CampaignSpec, info: dict | None, spawn: bool) -> CampaignSpec:
    """spec with the airframe, scenario and seed the vehicle flies (info: sim_info), which the
    store records. UsageError (exit 2, nothing flew; one line: why, and what to do) when an
    asked one differs, or when one was asked of a vehicle that does not say (so it cannot be
    checked)."""
    asked = {k: v for k, v in (("airframe", spec.airframe), ("scenario", spec.scenario),
                               ("seed", spec.seed)) if v is not None}
    flags = " ".join(f"--{k} {v}" for k, v in asked.items())
    if info is None:
        if asked and not spawn:
            raise UsageError(f"{flags}: the vehicle does not say what it simulates (command "
                           f"{CMD_SIM_INFO} unsupported), so --connect cannot check it; drop "
                           "the flag(s): the running vehicle's airframe and scenario are flown")
        return dataclasses.replace(spec, airframe=spec.airframe or UNKNOWN,
                                   scenario=spec.scenario or UNKNOWN)
    differ = [k for k, v in asked.items()
              if (v != info[k] if k == "seed" else _name(str(v)) != _name(info[k]))]
    if differ:
        running = ", ".join(f"{k} {info[k] if info[k] is not None else '-'}" for k in differ)
        want = " ".join(f"--{k} {asked[k]}" for k in differ)
        raise UsageError(f"{want}: the running plant flies {running}, and a running plant's "
                       f"airframe, scenario and seed cannot be changed over the link; restart "
                       f"sitl-plant with {want}, or drop the flag(s) to fly (and record) the "
                       f"plant's own")
    return dataclasses.replace(spec, airframe=info["airframe"], scenario=info["scenario"],
                               seed=info["seed"])


def full_speed(vehicle: Vehicle, info: dict | None, stack: contextlib.ExitStack,
               out=sys.stdout) -> None:
    """On a plant in paced lockstep (a person's: SIM_SPEED_FAC > 0), run lockstep as fast as
    the peer answers for the campaign, and put the value back when the stack closes (at the
    end, after an error, after Ctrl-C). Not in lockstep, or not our plant: nothing to do."""
    if info is None or not info["lockstep"]:
        return
    try:
        before = param.get(vehicle, SPEED_PARAM)
    except GcsError:
        return
    if before == 0:
        return
    param.set_(vehicle, SPEED_PARAM, 0.0)

    def restore() -> None:
        with contextlib.suppress(GcsError):
            param.set_(vehicle, SPEED_PARAM, before)
    stack.callback(restore)
    print(f"lockstep at full speed for the campaign ({SPEED_PARAM} {before:g} -> 0; "
          f"{before:g} again afterwards)", file=out)


def _record_payload(vehicle: Vehicle, controller: str) -> None:
    """For a law that carries a payload (seed 004), the payload's ODOMETRY in the tlogs, from
    its own component (docs/architecture.md, "The payload on the wire"); a vehicle without a
    payload has no component 169, which is refused here, before anything flies."""
    from offboard.controllers import law_named
    if not law_named(controller).payload:
        return
    try:
        vehicle.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ODOMETRY,
                        1e6 / RECORD_RATE_HZ, compid=PAYLOAD_COMPID, timeout_s=1.0, retries=2)
    except GcsError:
        raise GcsError(f"{controller} carries a payload and the vehicle has none (component "
                       f"{PAYLOAD_COMPID} does not answer): fly a scenario with a [payload] "
                       "table, such as seed004_helix") from None


def _configure_offboard(vehicle: Vehicle, spec: CampaignSpec) -> None:
    traj = spec.trajectory()
    values = {"OFB_CTRL": P.LAW_VALUES[spec.controller], "OFB_RATE_HZ": spec.rate_hz,
              **P.trajectory_values(spec.traj, traj.params), **spec.gains}
    for name, value in values.items():
        param.set_(vehicle, name, value, OFFBOARD_COMPID)
    # through the plant to the offboard and back: twice the links a plant command crosses
    result = vehicle.command(CMD_TRIAL, ACT_LOAD, compid=OFFBOARD_COMPID, retries=10)
    if result != mavlink.MAV_RESULT_ACCEPTED:
        raise GcsError(f"the offboard refused to load the trajectory/controller: "
                       f"{vehicle.last_statustext or result}")


def _takeoff(vehicle: Vehicle, altitude_m: float, stop=None, fresh: bool = False,
             watch=None, then=None) -> None:
    """Arm and take off to altitude_m above home, then wait for Hold. watch(): raises
    ProcessDied when a spawned process has died (gcs_cli.crash.SpawnWatch). then(): called
    once the takeoff is accepted (or the vehicle was already flying), before the climb.

    Back to back: in lockstep the plant's clock runs many times faster than ours, and PX4
    disarms when no takeoff follows arming within COM_DISARM_PRFLT (sim seconds)."""
    def plant_hb(m):
        return m.get_srcComponent() == PLANT_COMPID

    # connect() has just seen one (a new one could take a second: heartbeats are 1 Hz);
    # fresh: the vehicle is known to be disarmed (the next heartbeats may predate it)
    hb = None if fresh else \
        vehicle.last_heartbeat or vehicle.recv("HEARTBEAT", 0.2, plant_hb)
    if hb is not None and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and \
            (mode := Mode.from_custom_mode(hb.custom_mode)) is not None and mode.is_auto:
        if then is not None:
            then()
        return   # already flying in an auto mode
    param.set_(vehicle, "MIS_TAKEOFF_ALT", altitude_m)
    action.arm(vehicle)
    action.takeoff(vehicle)
    if then is not None:
        then()
    t_arm = time.monotonic()
    deadline = t_arm + 60.0
    armed_seen = False   # a heartbeat sent before the arm, still queued, is not a disarm
    while time.monotonic() < deadline:
        if stop is not None and stop():
            raise KeyboardInterrupt
        if watch is not None:
            watch()
        hb = vehicle.recv("HEARTBEAT", 0.5 if watch is not None else 1.0, plant_hb)
        if hb is None:
            continue
        armed = bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        armed_seen = armed_seen or armed
        if not armed and (armed_seen or time.monotonic() - t_arm > 3.0):
            raise GcsError(f"the vehicle disarmed during takeoff: "
                           f"{vehicle.last_statustext or 'see the plant log'}")
        if Mode.from_custom_mode(hb.custom_mode) is Mode.AUTO_LOITER:
            return
    raise GcsError("takeoff did not complete (no Hold within 60 s)")


def _log_order(name: str) -> tuple[str, int]:
    """PX4's and the plant's HH_MM_SS.ulg, then HH_MM_SS_1.ulg, ... (a second flight in the
    same second): in the order they were written."""
    stem = name.rsplit(".", 1)[0]
    head, _sep, n = stem[8:].partition("_")
    return (stem[:8] + head, int(n) if n.isdigit() else 0)


def flight_log(vehicle: Vehicle, root: Path | None) -> Path | str | None:
    """The vehicle's log of the flight under way (armed: PX4 logs from arming to disarming, one
    .ulg, docs/logs.md): the newest under log/. root: a spawned plant's root directory (the file
    is read there); None: ask the vehicle over MAVLink FTP and return the file's
    ``mftp://[;comp=1]/log/...`` URI. None when it has none (or no FTP)."""
    if root is not None:
        logs = [(p.parent.name, _log_order(p.name), p) for p in Path(root).glob("log/*/*.ulg")]
        return max(logs)[2] if logs else None
    from gcs_cli.ftp_client import FtpError, list_directory
    try:
        days = sorted(n for kind, n, _ in list_directory(vehicle, "/log") if kind == "D")
        for day in reversed(days):
            files = [n for kind, n, _ in list_directory(vehicle, f"/log/{day}")
                     if kind == "F" and n.endswith(".ulg")]
            if files:
                return f"mftp://[;comp={PLANT_COMPID}]/log/{day}/{max(files, key=_log_order)}"
    except FtpError:
        pass
    return None


def run(spec: CampaignSpec, store, connect_url: str | None, spawn: bool,
        out=sys.stdout, check=None, vehicle: Vehicle | None = None, stop=None,
        resume=None, watch=None) -> int:
    """Fly the campaign; returns the campaign id. Raises GcsError on failure to start.

    vehicle: an open connection to fly on instead of connecting to connect_url (left open: a
    caller that flies many campaigns on one vehicle, as `gcs reproduce`, connects once).
    stop() true: the campaign ends as on Ctrl-C (interrupted, KeyboardInterrupt raised), for a
    caller that flies campaigns in threads (the main thread alone gets the Ctrl-C).

    check(spec) -> note, if given, runs once the airframe is known and before anything moves
    (before spawning; with --connect once the vehicle has said what it flies): the planner's
    feasibility check of `gcs trial run`; what it returns is kept as the campaign's note.

    resume (gcs_cli.resume.ResumePoint): continue that stored campaign from its iteration
    resume.k, the spawned offboard given resume.memory (the learner memory after k - 1).

    watch: how the pair's death is seen, for a caller that spawned the pair of ``vehicle``
    itself (`gcs reproduce`: gcs_cli.crash.SpawnWatch of it); by default SpawnWatch of the pair
    spawned here, or LinkWatch (silence) of a connected one.

    A plant or offboard that dies meanwhile (gcs_cli/crash.py) is reported at once on stderr
    (which, how, its last lines), its iteration stored as aborted, and GcsError raised."""
    spec.validate()
    stack = contextlib.ExitStack()
    with stack:
        memory = root = None
        if spawn:
            from gcs_cli.spawn import spawned
            log_dir = Path(store.root) / "logs" / time.strftime("%Y%m%d-%H%M%S")
            memory = log_dir / "learner.json"
            log_dir.mkdir(parents=True, exist_ok=True)
            if resume is not None and resume.memory is not None:
                shutil.copyfile(resume.memory, memory)   # the offboard's own copy to load
            spec = dataclasses.replace(spec, airframe=spec.airframe or DEFAULT_AIRFRAME,
                                       scenario=spec.scenario or DEFAULT_SCENARIO)
            if check is not None:
                spec = dataclasses.replace(spec, note=check(spec))
            sp = stack.enter_context(spawned(spec.airframe, spec.scenario, spec.seed,
                                             ["--memory", str(memory)], log_dir=log_dir))
            watch = SpawnWatch(sp)
            connect_url = sp.gcs_url
            root = sp.plant.root
            print(f"spawned sitl-plant + offboard in lockstep (logs in {log_dir})", file=out)
        elif watch is None:
            watch = LinkWatch()
        if vehicle is None or spawn:
            vehicle = connect(connect_url, timeout_s=5.0)
            stack.callback(vehicle.close)
        info = sim_info(vehicle)
        spec = flown(spec, info, spawn)   # before anything moves: a mismatch is refused
        if not spawn:
            print(f"the vehicle flies airframe {spec.airframe}, scenario {spec.scenario}, "
                  f"seed {spec.seed if spec.seed is not None else '-'} (recorded as such)",
                  file=out)
            if check is not None and spec.airframe != UNKNOWN:
                spec = dataclasses.replace(spec, note=check(spec))
        try:   # a parameter read answers at once (heartbeats come only once a second)
            param.get(vehicle, "OFB_CTRL", OFFBOARD_COMPID)
        except GcsError:
            raise GcsError("no offboard computer (compid 191) answers through the vehicle: "
                           "start `offboard` on its API link, or use --spawn") from None
        _configure_offboard(vehicle, spec)
        if resume is not None:   # the memory it continues from, before anything moves
            from gcs_cli.resume import check_memory
            check_memory(vehicle, resume, spawn)
        for msg_id in (mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,   # for the tlogs and plots
                       mavlink.MAVLINK_MSG_ID_ATTITUDE):
            vehicle.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / RECORD_RATE_HZ)
        _record_payload(vehicle, spec.controller)
        start = spec.trajectory().start_sample()
        spawn_watch = watch if isinstance(watch, SpawnWatch) else None
        # configured, armed and sent off at the plant's own pace (little telemetry to wade
        # through, and a lost takeoff command's retry comes before PX4's preflight disarm),
        # then as fast as lockstep goes
        _takeoff(vehicle, max(1.0, -start.pos_ned_m[2]), stop, watch=spawn_watch,
                 then=None if spawn else lambda: full_speed(vehicle, info, stack, out))
        ulog = flight_log(vehicle, root)      # armed: the flight's log is open now
        if resume is None:
            cid, first, wall_before, sim_total_s = \
                store.create_campaign(_campaign_config(spec, spawn)), 0, 0.0, 0.0
        else:
            cid, first = resume.campaign_id, resume.k
            wall_before, sim_total_s = store.reopen_campaign(cid)
        progress = Progress(spec.iterations)
        wall0 = time.monotonic()
        status = "done"
        died = None
        try:
            for k in range(first, spec.iterations):
                iid = store.begin_iteration(cid, k, math.nan)
                tlog_path = store.tlog_path(cid, k)
                from gcs_cli.tlog import TlogWriter
                for attempt in range(3):
                    with TlogWriter(tlog_path) as tlog:
                        result, metrics, reason = fly_iteration(
                            vehicle, k, RESET_MODES[spec.reset], tlog, progress,
                            timeout_s=max(30.0, 3 * spec.trajectory().duration_s), stop=stop,
                            watch=watch)
                    if not (k > 0 and spec.reset == "sim" and attempt < 2 and
                            result != mavlink.MAV_RESULT_ACCEPTED and NOT_ARMED in reason):
                        break
                    # the last iteration crashed or landed and the vehicle disarmed; the sim
                    # reset puts it at the reference's start anyway, so take off again and fly
                    # k as if nothing had happened (else the campaign's length would hang on
                    # a race between the disarm and this START)
                    print(f"  k = {k}: the vehicle disarmed after k = {k - 1}; taking off "
                          "again", file=out)
                    vehicle.last_heartbeat = None
                    _takeoff(vehicle, max(1.0, -start.pos_ned_m[2]), stop, fresh=True,
                             watch=spawn_watch)
                if result != mavlink.MAV_RESULT_ACCEPTED:
                    store.fail_iteration(iid, reason or f"offboard result {result}")
                    progress.done(k, f"FAILED: {reason or result}")
                    status = "failed"
                    break
                learner_path = None
                if memory is not None and memory.exists():
                    learner_path = store.learner_path(cid, k)
                    shutil.copyfile(memory, learner_path)
                kept = {n: v for n, v in metrics.items()
                        if n not in NOT_METRICS and not n.startswith(STREAMED)}
                store.finish_iteration(iid, kept, tlog_path, learner_path,
                                       sim_start_s=metrics.get("T_RUN0", math.nan),
                                       sim_end_s=metrics.get("T_RUN0", math.nan)
                                       + metrics.get("DUR", math.nan), ulog_path=ulog)
                sim_total_s += metrics.get("DUR", 0.0)
                progress.done(k, f"RMSE {metrics.get('RMSE_POS', math.nan):.3f} m, max "
                              f"{metrics.get('EMAX_POS', math.nan):.3f} m")
        except ProcessDied as exc:    # said at once; then the store, then the survivor stops
            died, status = exc, ABORTED
            progress.done(k, f"ABORTED: {exc.who} died")
            exc.tell()
            store.fail_iteration(iid, str(exc), status=ABORTED)
        except KeyboardInterrupt:
            status = "interrupted"
            vehicle.send_command(CMD_TRIAL, ACT_ABORT, compid=OFFBOARD_COMPID)
            raise
        finally:
            # sim time flown in the iterations' runs (fly-back and resets not counted)
            store.finish_campaign(cid, status, wall_before + time.monotonic() - wall0,
                                  sim_total_s)
            if died is None:
                with contextlib.suppress(GcsError):
                    action.hold(vehicle)
        if died is not None:
            again = f"gcs trial resume {cid} " + ("--spawn" if spawn else
                                                  f"--connect {connect_url or 'URL'}")
            raise GcsError(f"campaign {cid} aborted at k = {k}: {died}; `{again}` continues it "
                           f"from k = {k}" + ("" if spawn else " once that process runs again"))
        if status != "done":
            raise GcsError(f"campaign {cid} stopped: an iteration failed ({reason or result}); "
                           f"`gcs trial show {cid}` has the details")
        return cid


def _campaign_config(spec: CampaignSpec, spawn: bool) -> dict:
    from gcs_cli.store import CampaignConfig
    traj = spec.trajectory()
    return CampaignConfig(
        name=spec.name or f"{spec.controller} on {spec.traj}", trajectory_spec=traj.to_spec(),
        controller=spec.controller, gains=spec.gains, scenario=spec.scenario, seed=spec.seed,
        airframe=spec.airframe, reset_mode=spec.reset, iterations_planned=spec.iterations,
        config={**asdict(spec), "spawn": spawn}, note=spec.note)
