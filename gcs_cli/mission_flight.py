"""The flight behind `gcs mission FILE.toml`: the standard steps as MAVLink missions the vehicle
flies in Mission mode, the research steps by the offboard computer, on telemetry in sim time.

Standard steps (takeoff, goto, hold, land, rtl): each run of consecutive ones is one mission
(gcs_cli/mission_formats.py steps_to_items: NAV_TAKEOFF, NAV_WAYPOINT with the goto's
tolerance_m as acceptance radius and SETTLE_S of hold, NAV_LOITER_TIME, NAV_LAND,
NAV_RETURN_TO_LAUNCH), uploaded with the mission protocol (gcs_cli/mission_transfer.py), started
by the mode change to Mission (and ARM when on the ground); a step is done when the vehicle
sends MISSION_ITEM_REACHED for its item (a land or rtl step: and when it disarmed). At the end of
a run the vehicle is put in Hold. trajectory: the offboard trial protocol (docs/protocol.md):
PARAM_SET of TRJ_KIND, <KIND>_<FIELD> (offboard.params.trajectory_values) and OFB_CTRL (the
law's own value) on compid 191, LOAD, START k (start mode 1 fly back, 0 now) until the final
ack, metrics from NAMED_VALUE_FLOAT; then Hold. param: PARAM_SET with read-back (between
missions).

Every wait is in simulated time (time_boot_ms of LOCAL_POSITION_NED, asked for at
POSITION_RATE_HZ with SET_MESSAGE_INTERVAL), so a lockstep run faster than real time waits the
same; a wall-clock guard catches a vehicle that stops talking. While a step waits, a progress
line gives the current item, the items reached and the distance to the current item. After a
failure (a timeout, the vehicle leaving Mission mode, a refusal) the remaining steps are
skipped and the vehicle lands in place (an offboard iteration is aborted first).
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable, NamedTuple

from gcs_cli import action, param
from gcs_cli.connection import (OFFBOARD_COMPID, PLANT_COMPID, GcsError, Vehicle, mavlink,
                                result_name)
from gcs_cli.mission_file import (STANDARD, START_MODES, GotoStep, HoldStep, LandStep,
                                  Mission, MissionError, ParamStep, RtlStep, TakeoffStep,
                                  TrajectoryStep, action_of)
from mavcore.statustext import Joiner
from mavcore.wire import ACT_ABORT, ACT_LOAD, ACT_START, CMD_TRIAL
from mavcore.px4_mode import Mode

POSITION_RATE_HZ = 20.0          # LOCAL_POSITION_NED on the GCS link, sim time
SILENCE_S = 5.0                  # wall seconds without telemetry = the vehicle is gone
SETTLE_S = 1.0                   # sim seconds inside a goto's tolerance that count as arrived


class StepResult(NamedTuple):
    number: int
    action: str
    status: str          # ok | failed | skipped
    sim_s: float
    wall_s: float
    measured: str


class StepFailed(GcsError):
    """A step that did not achieve its goal (the message is the measured reason)."""


class Monitor:
    """Latest telemetry, fed by a pymavlink message hook: it sees every message whichever helper
    (action, param, Vehicle.command) is reading the link at the time."""

    def __init__(self, vehicle: Vehicle, say: Callable[[str], None]):
        self.vehicle, self.say = vehicle, say
        self.pos_ned_m: tuple[float, float, float] | None = None
        self.vel_ned_m_s = (0.0, 0.0, 0.0)
        self.sim_s = 0.0
        self.heard_wall = time.monotonic()
        self.armed, self.mode = False, None
        self.home = None
        self.named: dict[str, float] = {}    # NAMED_VALUE_FLOAT of compid 191 (metrics)
        self.trial_acks: list = []           # COMMAND_ACK of the trial protocol (31012)
        self.offboard_text = ""              # last STATUSTEXT of compid 191 (reasons)
        self.vehicle_text = ""               # last warning STATUSTEXT of the vehicle
        self.mission_current = None          # newest MISSION_CURRENT
        self.reached: list[int] = []         # MISSION_ITEM_REACHED seqs since track_mission()
        self._texts = Joiner()               # its own: Vehicle.command joins the same messages
        vehicle.conn.message_hooks.append(self._hook)

    def _hook(self, _conn, msg) -> None:
        if msg.get_srcSystem() != self.vehicle.sysid:
            return
        mtype, comp = msg.get_type(), msg.get_srcComponent()
        if comp == PLANT_COMPID:
            if mtype == "LOCAL_POSITION_NED":
                self.pos_ned_m, self.vel_ned_m_s = (msg.x, msg.y, msg.z), (msg.vx, msg.vy, msg.vz)
            if mtype in ("LOCAL_POSITION_NED", "ATTITUDE", "GLOBAL_POSITION_INT"):
                self.sim_s = max(self.sim_s, msg.time_boot_ms * 1e-3)
                self.heard_wall = time.monotonic()
            elif mtype == "HEARTBEAT":
                self.armed, self.mode = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED), \
                    Mode.from_custom_mode(msg.custom_mode)
            elif mtype == "HOME_POSITION":
                self.home = msg
            elif mtype == "MISSION_CURRENT":
                self.mission_current = msg
            elif mtype == "MISSION_ITEM_REACHED" and msg.seq not in self.reached:
                # the vehicle repeats the last one at 1 Hz; a new mission stops the repeats
                # (read before the upload's ACK, so track_mission() after it forgets them)
                self.reached.append(msg.seq)
        elif comp == OFFBOARD_COMPID and mtype == "NAMED_VALUE_FLOAT":
            self.named[msg.name.rstrip("\x00")] = msg.value
        elif comp == OFFBOARD_COMPID and mtype == "COMMAND_ACK" and msg.command == CMD_TRIAL:
            self.trial_acks.append(msg)
        if mtype == "STATUSTEXT" and (comp == OFFBOARD_COMPID or
                                      msg.severity <= mavlink.MAV_SEVERITY_WARNING):
            text, whole = self._texts.add_message(msg)   # chunks joined
            if not whole:
                return
            if comp == OFFBOARD_COMPID:
                self.offboard_text = text
            else:
                self.vehicle_text = text
            self.say(f"      [{'offboard' if comp == OFFBOARD_COMPID else 'vehicle'}] {text}")

    def track_mission(self) -> None:
        """A new mission was uploaded (its ACK read): forget the items of the last one."""
        self.reached, self.mission_current = [], None

    def pump(self, timeout_s: float = 0.1) -> None:
        self.vehicle.conn.recv_match(blocking=True, timeout=timeout_s)

    def wait(self, done: Callable[[], bool], sim_timeout_s: float, what: str,
             every: Callable[[], str] | None = None, period_s: float = 2.0) -> float:
        """Pump until done() (returns the sim seconds waited); StepFailed after sim_timeout_s
        of sim time, GcsError when the vehicle falls silent. every() is printed each period_s
        of sim time."""
        start = time.monotonic()
        while self.sim_s == 0.0 and time.monotonic() - start < SILENCE_S:
            self.pump()     # the vehicle's clock first: a sim-time bound needs its start
        t0, next_line = self.sim_s, self.sim_s + period_s
        # Lockstep runs at least real time; the margin covers a slow start.
        wall_end = time.monotonic() + sim_timeout_s + 3 * SILENCE_S
        while not done():
            if self.sim_s - t0 >= sim_timeout_s:
                raise StepFailed(f"{what}: not within {sim_timeout_s:g} s (sim)"
                                 + (f"; {every()}" if every is not None else ""))
            now = time.monotonic()
            if now - self.heard_wall > SILENCE_S or now > wall_end:
                raise GcsError(f"no telemetry from the vehicle for {SILENCE_S:g} s wall while "
                               f"waiting for {what}: is the plant still running?")
            if every is not None and self.sim_s >= next_line:
                self.say(f"      t+{self.sim_s - t0:5.1f} s  {every()}")
                next_line = self.sim_s + period_s
            self.pump()
        return self.sim_s - t0

    def position(self) -> tuple[float, float, float]:
        if self.pos_ned_m is None:
            self.wait(lambda: self.pos_ned_m is not None, 5.0, "LOCAL_POSITION_NED")
        return self.pos_ned_m


def _fmt_ned(p) -> str:
    return f"N {p[0]:.2f} E {p[1]:.2f} D {p[2]:.2f}"


def _alt(pos_ned_m) -> str:
    """Altitude above home (m) without a '-0.00' on the ground."""
    alt_m = -pos_ned_m[2]
    return f"{0.0 if abs(alt_m) < 0.005 else alt_m:.2f} m"


class Flight:
    """One mission flown on one vehicle: a runner per action, each returning its measurement."""

    def __init__(self, vehicle: Vehicle, mission: Mission, say: Callable[[str], None]):
        self.vehicle, self.mission, self.say = vehicle, mission, say
        self.mon = Monitor(vehicle, say)
        self.iteration_running = False
        self.segment: dict[int, tuple] = {}   # step number -> (item seq, MappedItem, count)

    def setup(self) -> None:
        self.vehicle.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,   # in sim time
                             mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 / POSITION_RATE_HZ)
        self.vehicle.command(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
        self.mon.position()
        self.mon.wait(lambda: self.mon.home is not None, 5.0, "HOME_POSITION")

    def check_params(self) -> None:
        """Before anything arms: every param step names a parameter its component has
        (asked of the vehicle: PARAM_REQUEST_READ, the list for a did-you-mean), with a value
        of its type. A wrong one is a MissionError (exit 2) and nothing flies."""
        for n, step in enumerate(self.mission.steps, 1):
            if not isinstance(step, ParamStep):
                continue
            where = f"{self.mission.path}: step {n} (param)"
            try:
                current = param.check_name(self.vehicle, step.name,
                                           param.COMPONENTS[step.component])
            except param.UnknownParamError as exc:
                raise MissionError(f"{where}: {exc}; fix the name (nothing has flown)") \
                    from None
            if isinstance(current, int) and not float(step.value).is_integer():
                raise MissionError(f"{where}: {step.name} is an integer parameter, value = "
                                   f"{step.value!r} is not; fix the value (nothing has flown)")

    # ---- the standard steps: one MAVLink mission per run of them ------------------------------
    def begin_segment(self, steps: list[tuple[int, object]]) -> None:
        """Upload the run of standard steps [(number, step)] as a mission and start it (Mission
        mode, ARM on the ground)."""
        from gcs_cli.mission_formats import steps_to_items
        from gcs_cli.mission_transfer import MISSION, TransferError, upload
        from mavcore.geo import Geo
        mon, v = self.mon, self.vehicle
        h = mon.home
        geo = Geo(h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3)
        takeoff_alt = float(param.get(v, "MIS_TAKEOFF_ALT")) if any(
            isinstance(st, TakeoffStep) and st.altitude_m is None for _, st in steps) else 0.0
        mapped = steps_to_items(steps, mon.position(), geo, takeoff_alt)
        try:
            upload(v.conn, v.sysid, MISSION, [m.item for m in mapped])
        except TransferError as exc:
            raise StepFailed(f"mission upload: {exc}") from None
        mon.track_mission()
        self.segment = {m.step: (k, m, len(mapped)) for k, m in enumerate(mapped)}
        self.say(f"      mission of {len(mapped)} items uploaded (steps "
                 f"{mapped[0].step}-{mapped[-1].step}); Mission mode")
        try:
            action.set_mode(v, "mission")
            mon.wait(lambda: mon.mode is Mode.AUTO_MISSION, 5.0, "Mission mode")
            if not mon.armed:
                action.arm(v)
        except action.ActionError as exc:
            raise StepFailed(str(exc)) from None

    def end_segment(self) -> None:
        """The mission's last item is done: Hold where it left the vehicle (if flying)."""
        self.segment = {}
        if self.mon.armed:
            action.hold(self.vehicle)

    def _progress(self, k: int, m, total: int) -> str:
        mon = self.mon
        cur = mon.mission_current.seq if mon.mission_current is not None else k
        reached = ",".join(map(str, mon.reached)) or "-"
        return (f"current item {cur} of {total}, reached {reached}, "
                f"{math.dist(mon.pos_ned_m, m.target_ned_m):.2f} m to item {k}")

    def _fly_item(self, number: int, sim_timeout_s: float, what: str) -> float:
        """Wait for MISSION_ITEM_REACHED of the step's item; StepFailed after sim_timeout_s or
        when the vehicle leaves Mission mode while armed."""
        k, m, total = self.segment[number]
        mon = self.mon
        rtl = m.item.command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH

        def done() -> bool:
            if k in mon.reached:
                return True
            if mon.armed and mon.mode is not Mode.AUTO_MISSION and not rtl:
                reason = f": {mon.vehicle_text}" if mon.vehicle_text else ""
                raise StepFailed(f"the vehicle left Mission mode for "
                                 f"{mon.mode.label if mon.mode else '?'} at item {k}{reason}")
            return False
        return mon.wait(done, sim_timeout_s, what, lambda: self._progress(k, m, total))

    def takeoff(self, s: TakeoffStep, number: int) -> str:
        k, m, _ = self.segment[number]
        target = -m.target_ned_m[2]
        self._fly_item(number, s.timeout_s, f"altitude {target:g} m (item {k}, NAV_TAKEOFF)")
        alt = -self.mon.pos_ned_m[2]
        return f"altitude {alt:.2f} m (target {target:g}, error {abs(alt - target):.2f} m)"

    def goto(self, s: GotoStep, number: int) -> str:
        k, m, _ = self.segment[number]
        target = m.target_ned_m
        t = self._fly_item(number, s.timeout_s, f"arrival within {s.tolerance_m:g} m of "
                           f"{_fmt_ned(target)} (item {k}, NAV_WAYPOINT)")
        pos = self.mon.pos_ned_m   # the acceptance radius is horizontal, as PX4's
        horiz = math.hypot(pos[0] - target[0], pos[1] - target[1])
        return f"arrival error {horiz:.2f} m horizontal, {abs(pos[2] - target[2]):.2f} m " \
               f"vertical at {_fmt_ned(target)} (reached after {t:.1f} s)"

    def hold(self, s: HoldStep, number: int) -> str:
        k, m, _ = self.segment[number]
        mon = self.mon
        here, drift = m.target_ned_m, [0.0]

        def track():   # the drift from the hold point once within NAV_ACC_RAD of it
            d = math.dist(mon.pos_ned_m, here)
            drift[0] = max(drift[0], d) if d < 2.0 else drift[0]
        mon.vehicle.conn.message_hooks.append(lambda _c, _m: track())
        try:
            self._fly_item(number, s.seconds + 30.0, f"{s.seconds:g} s of hold (item {k}, "
                           "NAV_LOITER_TIME)")
        finally:
            mon.vehicle.conn.message_hooks.pop()
        return f"held {s.seconds:g} s (sim) at {_fmt_ned(here)}, max drift {drift[0]:.2f} m"

    def land(self, s: LandStep, number: int | None = None) -> str:
        mon = self.mon
        if number is None or number not in self.segment:   # in place, outside a mission
            action.land(self.vehicle)
        else:
            k, _, _ = self.segment[number]
            self._fly_item(number, s.timeout_s, f"touchdown (item {k}, NAV_LAND)")
        mon.wait(lambda: not mon.armed, s.timeout_s, "touchdown and disarm",
                 lambda: f"altitude {_alt(mon.pos_ned_m)}")
        return f"landed and disarmed at N {mon.pos_ned_m[0]:.2f} E {mon.pos_ned_m[1]:.2f}"

    def rtl(self, s: RtlStep, number: int) -> str:
        k, _, _ = self.segment[number]
        mon = self.mon
        t0 = mon.sim_s
        self._fly_item(number, s.timeout_s, f"return to launch (item {k})")
        mon.wait(lambda: not mon.armed, max(1.0, s.timeout_s - (mon.sim_s - t0)),
                 "return, touchdown and disarm", lambda: f"at {_fmt_ned(mon.pos_ned_m)}")
        return f"returned, landed and disarmed at N {mon.pos_ned_m[0]:.2f} E " \
               f"{mon.pos_ned_m[1]:.2f}"

    def trajectory(self, s: TrajectoryStep, number: int) -> str:
        from offboard.params import LAW_VALUES, law_name, trajectory_values
        from mavcore.model.trajectories import make_trajectory
        traj = make_trajectory(s.kind, dict(s.set))
        values = trajectory_values(s.kind, traj.params)
        if s.controller is not None:
            values["OFB_CTRL"] = float(LAW_VALUES[s.controller])
        for name, value in values.items():
            param.set_(self.vehicle, name, value, OFFBOARD_COMPID)
        try:   # a value this GCS does not know: an offboard of another version
            law = s.controller or law_name(param.get(self.vehicle, "OFB_CTRL", OFFBOARD_COMPID))
        except ValueError as exc:
            raise StepFailed(f"offboard: {exc}") from None
        self._trial(ACT_LOAD, "LOAD")
        rmse = []
        for k in range(s.iterations):
            m = self._start(k, START_MODES[s.start], s.timeout_s or traj.duration_s + 60.0,
                            traj.duration_s)
            rmse.append(m.get("RMSE_POS", math.nan))
            self.say(f"      iteration {k}: rmse {rmse[-1]:.3f} m, max "
                     f"{m.get('EMAX_POS', math.nan):.3f} m, sat {m.get('SAT', 0):.0f}")
        end = traj.sample(traj.duration_s).pos_ned_m
        mon = self.mon
        try:   # the offboard holds the end point: brake there (up to 3 s) before Hold
            mon.wait(lambda: math.hypot(*mon.vel_ned_m_s) < 0.3, 3.0, "stopping")
        except StepFailed:
            pass
        action.hold(self.vehicle)
        off_end = math.dist(mon.pos_ned_m, end)
        emax = m.get("EMAX_POS", math.nan)
        errors = f"rmse {rmse[0]:.3f} m, max {emax:.3f} m" if len(rmse) == 1 else \
            f"rmse {rmse[0]:.3f} -> {rmse[-1]:.3f} m over {len(rmse)} iterations (last max " \
            f"{emax:.3f} m)"
        return f"{s.kind} with {law}: {errors}; Hold {off_end:.2f} m from the end point"

    def _trial(self, act: int, what: str) -> None:
        result = self.vehicle.command(CMD_TRIAL, act, compid=OFFBOARD_COMPID)
        if result != mavlink.MAV_RESULT_ACCEPTED:
            raise StepFailed(f"offboard {what} refused ({result_name(result)})"
                             + (f": {self.vehicle.last_statustext}"
                                if self.vehicle.last_statustext else ""))

    def _start(self, k: int, mode: int, sim_timeout_s: float,
               duration_s: float) -> dict[str, float]:
        """START k and wait for the final ack; the NAMED_VALUE_FLOAT metrics sent before it."""
        v, mon = self.vehicle, self.mon
        mon.named, mon.trial_acks = {}, []
        shown = [-1]
        sent_wall = time.monotonic()

        def final() -> bool:
            if not mon.trial_acks:
                if time.monotonic() - sent_wall > 3.0:
                    raise GcsError("the offboard computer (compid 191) did not answer START: "
                                   "is `offboard` running on the vehicle's API link?")
                return False
            last = mon.trial_acks[-1]
            if last.result == mavlink.MAV_RESULT_IN_PROGRESS and \
                    last.progress // 25 != shown[0] // 25:
                shown[0] = last.progress
                self.say(f"      iteration {k}: {last.progress:3d} % of the reference")
            return last.result != mavlink.MAV_RESULT_IN_PROGRESS
        v.send_command(CMD_TRIAL, ACT_START, k, mode, compid=OFFBOARD_COMPID)
        self.iteration_running = True

        def line() -> str:   # T_RUN0: sim time of the reference's t = 0, sent by the offboard
            t0 = mon.named.get("T_RUN0")
            where = f"at {_fmt_ned(mon.pos_ned_m)}"
            return f"{where}, flying back to the start" if t0 is None else \
                f"{where}, reference t={min(mon.sim_s - t0, duration_s):.1f}/{duration_s:g} s"
        mon.wait(final, sim_timeout_s, f"the end of iteration {k}", line,
                 max(2.0, duration_s / 8))
        self.iteration_running = False
        result = mon.trial_acks[-1].result
        if result != mavlink.MAV_RESULT_ACCEPTED:
            hint = " (arm and take off first)" \
                if result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED else ""
            raise StepFailed(f"iteration {k}: {result_name(result)}{hint}: "
                             f"{mon.offboard_text or 'no reason given'}")
        return dict(mon.named)

    def param(self, s: ParamStep, number: int) -> str:
        value = param.set_(self.vehicle, s.name, repr(s.value) if isinstance(s.value, float)
                           else str(s.value), param.COMPONENTS[s.component])
        return f"{s.name} = {value:g} ({s.component})"

    def make_safe(self) -> str:
        """After a failure: abort an iteration, then land in place if still armed."""
        if self.iteration_running:
            self.vehicle.send_command(CMD_TRIAL, ACT_ABORT, compid=OFFBOARD_COMPID)
            self.iteration_running = False
        if not self.mon.armed:
            return "vehicle disarmed: nothing to do"
        try:
            self.say("safety: landing in place")
            return "safety: " + self.land(LandStep())
        except GcsError as exc:
            try:
                action.hold(self.vehicle)
                return f"safety: landing failed ({exc}); vehicle in Hold"
            except GcsError:
                return f"safety: landing failed ({exc}); the vehicle may still be flying"

    def run(self) -> list[StepResult]:
        results: list[StepResult] = []
        steps = self.mission.steps
        self.setup()
        self.check_params()
        for n, step in enumerate(steps, 1):
            name = action_of(step)
            self.say(f"[{n}/{len(steps)}] {name}: {_describe(step)}")
            t_sim, t_wall = self.mon.sim_s, time.monotonic()
            status, measured = "ok", ""
            try:
                if isinstance(step, STANDARD) and n not in self.segment:
                    run = [(n, step)]
                    for m, nxt in enumerate(steps[n:], n + 1):
                        if not isinstance(nxt, STANDARD):
                            break
                        run.append((m, nxt))
                    self.begin_segment(run)
                measured = getattr(self, name)(step, n)
                if self.segment and max(self.segment) == n:
                    self.end_segment()
            except KeyboardInterrupt:
                status, measured = "failed", "interrupted (Ctrl-C)"
            except GcsError as exc:
                status, measured = "failed", str(exc)
            results.append(StepResult(n, name, status, self.mon.sim_s - t_sim,
                                      time.monotonic() - t_wall, measured))
            self.say(f"      {status}: {measured}")
            if status != "ok":
                self.segment = {}
                self.say(self.make_safe())
                results += [StepResult(m, action_of(s), "skipped", 0.0, 0.0, "")
                            for m, s in enumerate(steps[n:], n + 1)]
                break
        return results


def _describe(step) -> str:
    def fmt(v) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k}={fmt(x)}" for k, x in v.items()) + "}"
        return f"{v:g}" if isinstance(v, float) else str(v)
    values = ((f.name, getattr(step, f.name)) for f in dataclasses.fields(step))
    return ", ".join(f"{k}={fmt(v)}" for k, v in values if v is not None and v != {}) or "-"
