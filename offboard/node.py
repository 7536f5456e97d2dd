"""The offboard node (compid 191): ODOMETRY in, the chosen law, SET_ATTITUDE_TARGET or
SET_ACTUATOR_CONTROL_TARGET out, every tick; trials commanded over MAVLink (docs/protocol.md).

The laws (offboard/controllers) and the trial state machine (offboard/trial.py) are pure; this
module does the I/O and the policy around them, as PX4's modules do for their libraries:
parameters -> law and trajectory, clamping and counting of outputs, the learner's memory file,
lockstep with the plant, and stopping when the plant's telemetry is lost.
"""
from __future__ import annotations

import logging
import math
import select
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink2

from offboard import params as P
from offboard.controllers import (REGISTRY, Law, VehicleEstimate, attitude_laws,
                                  make_controller)
from offboard.metrics import AttitudeAccumulator, PayloadAccumulator
from offboard.payload_link import PayloadFeed, tracked, vehicle_reference
from offboard.output import AttitudeOut, normalise
from mavcore.model.trajectories import make_trajectory
from offboard.trial import Phase, TrialRunner, elapsed_s
from mavcore import statustext
from mavcore.link import Endpoint, Link
from mavcore.params.protocol import ParamProtocol, ParamRejected
from mavcore.params.store import ParamStore
from mavcore.signing import UNSIGNED_ACCEPTED, read_key_file
from mavcore.fastcodec import (OdometryFrame, decode_odometry,
                                pack_set_attitude_target, skippable, source)
from mavcore.model.airframe import load_airframe
from mavcore.model.rotation import q_to_euler, rotate_frd_to_ned

# Message ids handle() reads; any other single-frame datagram (the plant's default API-link
# streams: ATTITUDE, SYS_STATUS, ...) is dropped unparsed (mavfast.skippable).
HANDLED_IDS = frozenset(getattr(mavlink2, f"MAVLINK_MSG_ID_{name}") for name in (
    "HEARTBEAT", "PARAM_REQUEST_READ", "PARAM_REQUEST_LIST", "PARAM_SET", "COMMAND_INT",
    "COMMAND_LONG", "COMMAND_ACK", "ODOMETRY"))
log = logging.getLogger("offboard")

from offboard.trial_protocol import TrialProtocol
from mavcore.px4_mode import Mode
from mavcore.wire import (CMD_LOCKSTEP, CMD_RESET, CMD_RESET_ACC, CMD_TRIAL, OFFBOARD_COMPID,
                          PAYLOAD_COMPID, PLANT_COMPID)

# A trial reset (31010, 31013) not acked within this wall time is asked again (a lost request or
# ack): the reset is idempotent and its trial starts from the same state whenever it lands.
RESET_RETRY_S = 0.3
LOCKSTEP_WATCHDOG_S = 1.5   # the telemetry watchdog in lockstep (s of wall time)
ESTIMATE_RATE_HZ = 20   # a law's own estimate on the wire during RUN (sim time; docs/protocol.md)
HOLD_LAW = "baseline_pid"   # flies everything but a trial's RUN phase (PX4-like position hold)
# ignore roll/pitch rates: attitude + thrust, yaw rate as feed-forward
ATT_MASK = (mavlink2.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
            | mavlink2.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE)


@dataclass
class NodeConfig:
    instance: int = 0
    bind: Endpoint | None = None          # default 0.0.0.0:14540+N (where the plant sends)
    plant: Endpoint | None = None         # default 127.0.0.1:14580+N
    airframe: str = "x500"                # the node's own model of the vehicle
    lockstep: bool = False
    memory: str | None = None             # learner memory file (JSON), loaded and saved
    telemetry_timeout_s: float = 0.5
    overrides: dict[str, float] = field(default_factory=dict)  # parameter values at start
    duration_s: float | None = None
    signing_key: str | None = None        # MAVLink 2 signing key file (mavcore/signing.py)


class OffboardNode(TrialProtocol):
    def __init__(self, cfg: NodeConfig):
        self.cfg = cfg
        n = cfg.instance
        self.sysid = n + 1
        self._plant_id = (self.sysid, PLANT_COMPID)
        self._payload_id = (self.sysid, PAYLOAD_COMPID)
        self.payload_feed = PayloadFeed()
        self.model = load_airframe(cfg.airframe)
        self.params = ParamStore(P.OFFBOARD_PARAMS, cfg.overrides)
        bind = cfg.bind or Endpoint("0.0.0.0", 14540 + n if n <= 9 else 14549)
        plant = cfg.plant or Endpoint("127.0.0.1", 14580 + n)
        key = read_key_file(cfg.signing_key) if cfg.signing_key else None   # KeyFileError
        self.link = Link("api", bind, plant, self.sysid, OFFBOARD_COMPID)
        if key is not None:   # sign everything; accept unsigned only what PX4 accepts
            self.link.enable_signing(key.secret, 0, key.timestamp,
                                     UNSIGNED_ACCEPTED.__contains__)
        self._text_id = 0   # STATUSTEXT chunk id counter (mavcore.statustext)
        self.protocol = ParamProtocol(self.params, lambda: [self.link])
        self.running = True
        self.est: VehicleEstimate | None = None
        self.last_stamp_us = -1
        self.last_odom_wall = None
        self.telemetry_lost = False
        self.plant_mode: Mode | None = None
        self.plant_armed = False
        self.clamped = 0
        self.lockstep_on = False
        self.lockstep_refused = False
        self.lockstep_period_us = 0        # the period the plant acked (µs)
        self._lockstep_asked_us = 0
        self.start_request = None          # (sender sysid, compid) of the running START
        self._next_hb = self._next_progress = 0.0
        self._lockstep_sent = self._mode_asked = 0.0
        self._run_started = None
        self._estimate_slot = -1   # the last ESTIMATE_RATE_HZ slot a law's estimate went out in
        self._att: AttitudeAccumulator | None = None   # attitude metrics of the current RUN
        self._pld: PayloadAccumulator | None = None     # payload metrics of the current RUN
        self._last_setpoint: bytes | None = None        # the newest setpoint frame sent
        self.repeats = 0                                # setpoints sent again (lockstep)
        self._reset_sent = 0.0                          # wall time of the newest reset request
        self._reset_acks: set[int] = set()              # its parts (31010, 31013) not yet acked
        # Lockstep: the reset counts only when the plant did every part in the period whose
        # state it was asked in (that period flies the reset's own setpoint) and its acks came
        # before the next state; otherwise it is asked again (docs/reliability.md).
        self._reset_tick_ms = 0                # sim time (ms) of the state it was asked in
        self._reset_ms: set[int] = set()       # sim times (ms) the plant says it did the parts
        self._reset_done_ms: int | None = None   # valid: RUN from the first state after this
        self._reset_again = False              # not valid: ask again at the next state
        self._reset_tries = 0                  # attempts in a row of this trial's reset
        self._last_dt_us = 0                   # stamp step of the newest state (lockstep: period)
        self._built_version = -1
        self.controller = self.trajectory = self.runner = None
        self.finished = None   # (k, values, text, ms) of the last finished iteration
        self.law: Law | None = None        # the registry's record of self.controller
        # the --memory file goes into the first learner built that it fits (the law a GCS
        # chooses after start-up, not only the default one; docs/reliability.md)
        self._memory_pending = bool(cfg.memory)
        self.build()

    # ---- law, trajectory, learner ------------------------------------------------------------
    @property
    def rate_hz(self) -> float:
        return self.params["OFB_RATE_HZ"]

    @property
    def law_name(self) -> str:
        """The law OFB_CTRL selects (a value no law declares -> ValueError)."""
        return P.law_name(self.params["OFB_CTRL"])

    def build(self) -> str:
        """(Re)build the law and the trajectory from the parameters; keeps the learner's memory
        when the law stays the same. Raises ValueError/TypeError with the reason."""
        v = self.params.values
        kind, fields = P.trajectory_overrides(v)
        trajectory = make_trajectory(kind, fields)
        law = REGISTRY[self.law_name]
        gains = P.law_gains(law.name, v)
        if "sample_dt_s" in gains:   # the learner's grid is the control period
            gains["sample_dt_s"] = 1.0 / self.rate_hz
        old, old_law = self.controller, self.law
        controller = law.factory(self.model, **gains)
        if hasattr(trajectory, "attitude") and not law.attitude:
            raise ValueError(f"{kind} needs a law with update_attitude: "
                             + ", ".join(attitude_laws()))
        kept = old is not None and old_law is law and law.learning
        if kept:   # same law: keep its memory
            controller.learner.set_state(old.learner.state())
        self.controller, self.law, self.trajectory = controller, law, trajectory
        if self._memory_pending and law.learning and not kept:
            self._load_memory()
        self.finished = None   # a result to send again belongs to what was built before
        self.hold_law = make_controller(HOLD_LAW, self.model)
        self.runner = TrialRunner(trajectory, v["OFB_SETTLE_TOL"], v["OFB_APPR_SPD"],
                                  v["OFB_APPR_TO"], v["OFB_EBOUND"])
        self._built_version = self.params.version
        return (f"{self.law_name} ({controller.mode} mode) on {kind} "
                f"{trajectory.duration_s:g} s at {self.rate_hz:g} Hz")

    def _learner(self):
        """The current law's learner; None for a law that declares no LearningController (or
        while no law is built: a learner reset clears the controller before rebuilding)."""
        return self.controller.learner if self.controller is not None and self.law.learning \
            else None

    def _load_memory(self) -> None:
        """The --memory file into the new learner: once (none yet counts as loaded); a file
        that does not fit this learner (another law's channels, another rate) waits for the
        next law built."""
        learner = self._learner()
        try:
            if learner is not None:
                learner.load(self.cfg.memory)
                log.info("learner memory loaded from %s (after %d iterations)",
                         self.cfg.memory, learner.iteration)
            self._memory_pending = False
        except FileNotFoundError:
            self._memory_pending = False
        except (ValueError, KeyError) as exc:
            log.warning("learner memory %s not loaded: %s", self.cfg.memory, exc)

    def _save_memory(self) -> None:
        learner = self._learner()
        if learner is not None and self.cfg.memory and not self._memory_pending:
            learner.save(self.cfg.memory)   # (a file not read yet is never overwritten)

    # ---- messages out -------------------------------------------------------------------------
    def notify(self, text: str, severity: int = mavlink2.MAV_SEVERITY_INFO) -> None:
        """STATUSTEXT; a text longer than 50 characters goes out in MAVLink 2 chunks, as the
        plant's (mavcore.statustext)."""
        log.info("STATUSTEXT %s", text)
        self._text_id = self._text_id % 0xFFFF + 1    # 1..65535: id 0 means "not chunked"
        for data, text_id, seq in statustext.split(text, self._text_id):
            self.link.send(self.link.mav.statustext_encode(severity, data, text_id, seq))

    def ack(self, target: tuple[int, int], command: int, result: int, progress: int = 0,
            result_param2: int = 0) -> None:
        self.link.send(self.link.mav.command_ack_encode(command, result, progress,
                                                        result_param2, *target))

    def plant_command(self, command: int, *p: float) -> None:
        p = list(p) + [0.0] * (7 - len(p))
        self.link.send(self.link.mav.command_long_encode(*self._plant_id, command, 0, *p))

    def _heartbeat(self) -> None:
        # base_mode bit 0 clear: MAVSDK takes flight modes from any heartbeat that sets it.
        self.link.send(self.link.mav.heartbeat_encode(
            mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0,
            mavlink2.MAV_STATE_ACTIVE if self.est else mavlink2.MAV_STATE_STANDBY))

    def send_command(self, cmd, stamp_us: int) -> bool:
        """Normalise with the node's own airframe model (offboard/output.py), count clamps,
        send; True if the command had to be clamped."""
        out = normalise(cmd, self.model)
        mav = self.link.mav
        if out.clamped:
            self.clamped += 1
        if isinstance(out, AttitudeOut):   # every tick: packed by mavfast, byte-identical
            frame = pack_set_attitude_target(
                mav, (stamp_us // 1000) & 0xFFFFFFFF, self.sysid, PLANT_COMPID, ATT_MASK,
                out.q_wxyz, 0.0, 0.0, out.yaw_rate_ff_rad_s, out.thrust_norm)
        else:
            frame = mav.set_actuator_control_target_encode(
                stamp_us, 0, self.sysid, PLANT_COMPID,
                [*out.torque_norm_frd, out.thrust_norm, 0, 0, 0, 0]).pack(mav)
        self.link.send_own_frame(frame)
        self._last_setpoint = frame   # answered again if this period's state comes again
        return out.clamped

    # ---- the tick -----------------------------------------------------------------------------
    def on_odometry(self, msg: OdometryFrame) -> None:
        if msg.time_usec <= self.last_stamp_us:   # the stream and lockstep copies of one state
            if msg.time_usec == self.last_stamp_us and self.cfg.lockstep and \
                    self._last_setpoint is not None:
                # the plant sent this period's state again (our setpoint, or its state, was
                # lost): the same setpoint again, not a new tick (docs/reliability.md)
                self.link.send_bytes(self.link.resigned(self._last_setpoint))
                self.repeats += 1
                self.last_odom_wall = time.monotonic()   # the plant is there, waiting for us
            return
        q = (msg.q1, msg.q2, msg.q3, msg.q4)
        vel_ned = rotate_frd_to_ned(q, (msg.vx, msg.vy, msg.vz))   # PX4: velocity in BODY_FRD
        est = VehicleEstimate(msg.time_usec * 1e-6, (msg.x, msg.y, msg.z), vel_ned, q,
                              (msg.rollspeed, msg.pitchspeed, msg.yawspeed))
        if self.payload_feed.state is not None:
            est = self.payload_feed.join(est, msg.time_usec, 1e6 / self.rate_hz)
        prev, prev_us = self.est, self.last_stamp_us
        self.est, self.last_stamp_us = est, msg.time_usec
        self._last_dt_us = msg.time_usec - prev_us if prev is not None else 0
        self.last_odom_wall = time.monotonic()
        if self.telemetry_lost:
            self.telemetry_lost = False
            self.notify("offboard: plant telemetry back")
        # from the integer stamps: exact, whatever the absolute time (lockstep determinism)
        dt = (msg.time_usec - prev_us) * 1e-6 if prev is not None else 1.0 / self.rate_hz
        self.tick(est, dt if dt > 0 else 1.0 / self.rate_hz, msg.time_usec)

    def tick(self, est: VehicleEstimate, dt_s: float, stamp_us: int) -> None:
        """One control period. The chosen law flies only the RUN phase, on trial time
        (t = 0 at the reference's start, the grid its learner indexes); every other phase
        (idle, switching, fly-back, final hold) is flown by the feedback-only hold law, so
        nothing is learned or fed forward outside a trial."""
        offboard = self.plant_mode is Mode.OFFBOARD
        runner, ctrl = self.runner, self.controller
        # a payload law's trial tracks the payload (offboard/payload_link.py)
        carry = self.law.payload and est.payload is not None
        if runner.phase is Phase.RESET and self._reset_done_ms is not None and \
                stamp_us // 1000 > self._reset_done_ms:
            # the first state after the period the plant reset in: the reference's t = 0
            self._reset_done_ms = None
            runner.reset_done(est.t_s)
        step = runner.step(tracked(est) if carry else est, est.t_s, offboard, saturated=False)
        if step.finished is not None:
            report = ctrl.end_iteration() if self.law.learning else None
            self._finish(step.finished, report)
        if step.phase is Phase.RUN:
            if self._run_started is None:
                self._run_started = est.t_s   # sim time of the reference's t = 0
                self.link.send(self.link.mav.named_value_float_encode(
                    (stamp_us // 1000) & 0xFFFFFFFF, b"T_RUN0", est.t_s))
                ctrl.reset()
                if self.law.learning:
                    ctrl.begin_iteration(runner.iteration)
                self._att = AttitudeAccumulator.for_trajectory(self.trajectory)
                self._pld = PayloadAccumulator.for_law(ctrl) if self.law.payload else None
            cmd = self._run_command(ctrl, est._replace(t_s=elapsed_s(est.t_s, self._run_started)),
                                    step.ref, dt_s)
            self._publish_estimate(ctrl, stamp_us)
        elif step.want_reset or (step.phase is Phase.RESET and (
                self._reset_again or time.monotonic() - self._reset_sent > RESET_RETRY_S)):
            # (again: the request or its ack was lost, or the ack came too late to tell which
            # state follows the reset)
            self._reset_tries = 0 if step.want_reset else self._reset_tries + 1
            step = step._replace(want_reset=True)
            # This setpoint is flown for the first period after the plant's reset: compute it
            # for the reset state itself, from a fresh hold law, so every trial starts alike.
            s = self.trajectory.sample(0.0)
            self._reset_to = s
            hold_ref = vehicle_reference(s, ctrl.payload_model) if carry else s
            at_start = VehicleEstimate(est.t_s, hold_ref.pos_ned_m, s.vel_ned_m_s,
                                       (math.cos(s.yaw_rad / 2), 0.0, 0.0,
                                        math.sin(s.yaw_rad / 2)), (0.0, 0.0, 0.0))
            self.hold_law.reset()
            # against the reference's own start sample (heading and acceleration included):
            # nothing of the hover before the reset may leak into the trial (determinism)
            cmd = self.hold_law.update(at_start, hold_ref, dt_s)
        else:
            if not offboard:
                self.hold_law.reset()   # commands are ignored outside OFFBOARD: no wind-up
            ref = vehicle_reference(step.ref, ctrl.payload_model) if carry else step.ref
            cmd = self.hold_law.update(est, ref, dt_s)
        if step.want_reset:   # before the setpoint, so the plant applies it this period
            s = self._reset_to    # on the reference: its position, heading, velocity at t = 0
            self.plant_command(CMD_RESET, *s.pos_ned_m, s.yaw_rad, *s.vel_ned_m_s)
            self._reset_acks = {CMD_RESET}   # RUN begins once every part is acked
            self._reset_tick_ms, self._reset_ms = stamp_us // 1000, set()
            self._reset_done_ms, self._reset_again = None, False
            if any(s.acc_ned_m_s2):   # and already tilted into its acceleration
                self.plant_command(CMD_RESET_ACC, *s.acc_ned_m_s2)
                self._reset_acks.add(CMD_RESET_ACC)
            self._reset_sent = time.monotonic()
        if self.send_command(cmd, stamp_us) and step.learning:
            runner.metrics.saturations += 1
        if step.want_offboard and not offboard:
            self._request_offboard()
        if self.start_request is not None and step.phase is Phase.RUN and \
                time.monotonic() >= self._next_progress:
            self.ack(self.start_request, CMD_TRIAL, mavlink2.MAV_RESULT_IN_PROGRESS, step.progress)
            self._next_progress = time.monotonic() + 0.5
        if step.failed:
            self._fail(step.failed)

    def _run_command(self, ctrl, est: VehicleEstimate, ref, dt_s: float):
        """The law's command in RUN (est on trial time): its attitude entry point for an
        attitude test kind (mavcore/model/trajectories/attitude.py; build() checked that the
        law declares AttitudeController), else update(); the attitude metrics record every
        tick."""
        att = None
        if hasattr(self.trajectory, "attitude"):
            att = self.trajectory.attitude(est.t_s, self.model.weight_n)
            cmd = ctrl.update_attitude(est, att, dt_s)
        else:
            cmd = ctrl.update(est, ref, dt_s)
        self._att.add(est.t_s, q_to_euler(est.q_wxyz), att.euler_rad if att else None,
                      getattr(cmd, "torque_frd_nm", None))
        if self._pld is not None and est.payload is not None:
            self._pld.add(est.t_s, est.payload.pos_ned_m, ref.pos_ned_m)
        return cmd

    def _publish_estimate(self, ctrl, stamp_us: int) -> None:
        """A law's own estimate (estimate_named_values(): e.g. 002's particle-filter d_hat) as
        NAMED_VALUE_FLOAT at ESTIMATE_RATE_HZ of sim time during RUN (docs/protocol.md), so a
        recorder can set it against the true disturbance; laws without one send nothing."""
        values = getattr(ctrl, "estimate_named_values", None)
        if values is None:
            return
        slot = stamp_us * ESTIMATE_RATE_HZ // 1_000_000
        if slot == self._estimate_slot:
            return
        self._estimate_slot = slot
        for name, value in values().items():
            self.link.send(self.link.mav.named_value_float_encode(
                (stamp_us // 1000) & 0xFFFFFFFF, name.encode(), value))

    def _request_offboard(self) -> None:
        """DO_SET_MODE OFFBOARD, at most every 0.3 s wall while the plant is not there yet (the
        setpoints streamed meanwhile are PX4's proof of life)."""
        now = time.monotonic()
        if now - self._mode_asked > 0.3:
            base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
                mavlink2.MAV_MODE_FLAG_SAFETY_ARMED if self.plant_armed else 0)
            self.plant_command(mavlink2.MAV_CMD_DO_SET_MODE, base, Mode.OFFBOARD.main,
                               Mode.OFFBOARD.sub)
            self._mode_asked = now

    def _finish(self, metrics, report) -> None:
        self._save_memory()
        att = self._att.result() if self._att is not None else None
        pld = self._pld.result() if self._pld is not None else None
        values = {**metrics.as_named_values(), **(att.as_named_values() if att else {}),
                  **(pld.as_named_values() if pld else {}), **self._law_funnel_report()}
        if report is not None:
            values["LRN_DU"] = math.sqrt(sum(u * u for u in report.update_rms))
        text = (f"iter {metrics.iteration}: rmse {metrics.rmse_pos_m:.3f} m, max "
                f"{metrics.max_err_pos_m:.3f} m")
        # kept for a ground station that lost some of it on the way (trial_protocol: a START
        # of the same iteration sent again is answered with this again, not flown again)
        self.finished = (metrics.iteration, values, text, (self.last_stamp_us // 1000)
                         & 0xFFFFFFFF)
        self._send_result(self.start_request)
        self.start_request = None

    def _send_result(self, target) -> None:
        """The finished iteration's NAMED_VALUE_FLOATs, its STATUSTEXT and the final ACCEPTED,
        whose result_param2 is the number of values sent (so a receiver knows it has all)."""
        k, values, text, stamp_ms = self.finished
        for name, value in values.items():
            self.link.send(self.link.mav.named_value_float_encode(stamp_ms, name.encode(),
                                                                  value))
        self.notify(text)
        if target is not None:
            self.ack(target, CMD_TRIAL, mavlink2.MAV_RESULT_ACCEPTED, 100, len(values))

    def _law_funnel_report(self) -> dict[str, float]:
        """A payload law's own funnel report (per NED axis: ticks outside +-kappa(t), largest
        excess in m), as NAMED_VALUE_FLOAT LVIOL_* / LEXC_* (docs/protocol.md)."""
        report = getattr(self.controller, "violation_report", None)
        if report is None or not self.law.payload:
            return {}
        r = report()
        return {**{f"LVIOL_{a}": float(n) for a, n in zip("NED", r.violations)},
                **{f"LEXC_{a}": x for a, x in zip("NED", r.max_excess_m)}}

    def _fail(self, reason: str) -> None:
        self.notify(f"offboard: {reason}"[:50], severity=mavlink2.MAV_SEVERITY_ERROR)
        log.warning("iteration failed: %s", reason)
        if self.start_request is not None:
            self.ack(self.start_request, CMD_TRIAL, mavlink2.MAV_RESULT_FAILED)
        self.start_request = None

    # ---- I/O loop -----------------------------------------------------------------------------
    def handle(self, msg) -> None:
        mtype = msg.get_type()
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if mtype == "ODOMETRY" and src in (self._plant_id, self._payload_id):   # frames the
            odom = OdometryFrame(msg.time_usec, msg.x, msg.y, msg.z, *msg.q, msg.vx,  # fast
                                 msg.vy, msg.vz, msg.rollspeed, msg.pitchspeed,   # path left
                                 msg.yawspeed)
            if src == self._plant_id:
                self.on_odometry(odom)
            else:
                self.payload_feed.on_odometry(odom)
        elif mtype == "HEARTBEAT" and src == self._plant_id:
            self.plant_mode = Mode.from_custom_mode(msg.custom_mode)
            self.plant_armed = bool(msg.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED)
        elif mtype in ("COMMAND_LONG", "COMMAND_INT") and msg.target_component == OFFBOARD_COMPID:
            self.on_command(msg)
        elif mtype == "COMMAND_ACK" and src == self._plant_id and \
                msg.target_component in (mavlink2.MAV_COMP_ID_ALL, OFFBOARD_COMPID):
            self.on_plant_ack(msg)
        elif mtype.startswith("PARAM_") and \
                getattr(msg, "target_component", -1) in (mavlink2.MAV_COMP_ID_ALL, OFFBOARD_COMPID):
            try:
                if mtype == "PARAM_REQUEST_LIST":
                    self.protocol.request_list(msg, self.link)
                elif mtype == "PARAM_REQUEST_READ":
                    self.protocol.request_read(msg, self.link)
                elif mtype == "PARAM_SET":
                    self.protocol.set(msg, self.link)
            except ParamRejected as exc:
                log.warning("param: %s", exc)

    def housekeeping(self, idle: bool = True) -> None:
        """Heartbeat, lockstep and telemetry watchdog. The watchdog only fires when the link is
        idle, so a slow tick of our own (e.g. a learner update) is not taken for a lost plant."""
        now = time.monotonic()
        if now >= self._next_hb:
            self._heartbeat()
            self._next_hb = now + 1.0
            if not self.cfg.lockstep:   # ODOMETRY at the control rate, in sim time
                self.plant_command(mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL,
                                   mavlink2.MAVLINK_MSG_ID_ODOMETRY, 1e6 / self.rate_hz)
                if self.law.payload:   # and the payload's, from its own component
                    self.link.send(self.link.mav.command_long_encode(
                        *self._payload_id, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                        mavlink2.MAVLINK_MSG_ID_ODOMETRY, 1e6 / self.rate_hz, 0, 0, 0, 0, 0))
        # Ask for lockstep until acked, and again whenever OFB_RATE_HZ changes the period (a
        # GCS sets the rate after start-up: the plant must step at the rate the law runs at).
        period = int(round(1e6 / self.rate_hz / 1000.0)) * 1000
        if self.cfg.lockstep and not self.lockstep_refused and now - self._lockstep_sent > 0.1 \
                and (not self.lockstep_on or period != self.lockstep_period_us):
            self.plant_command(CMD_LOCKSTEP, 1, period)
            self._lockstep_sent, self._lockstep_asked_us = now, period
        # In lockstep a silent plant is a paused one (no time passes without our setpoint), so
        # the watchdog waits out the plant's own lockstep timeout (1 s: then it runs on in real
        # time and its telemetry comes back) instead of failing a trial on a starved CPU.
        timeout = max(self.cfg.telemetry_timeout_s, LOCKSTEP_WATCHDOG_S) if self.lockstep_on \
            else self.cfg.telemetry_timeout_s
        if idle and self.last_odom_wall is not None and not self.telemetry_lost and \
                now - self.last_odom_wall > timeout:
            self.telemetry_lost = True
            self.lockstep_on = False
            self.notify("offboard: plant telemetry lost, setpoints stopped", 3)
            if self.runner.phase not in (Phase.IDLE, Phase.HOLD):
                self.runner.abort()
                self._fail("plant telemetry lost")
        self.protocol.pump()

    def run(self) -> None:
        end = time.monotonic() + self.cfg.duration_s if self.cfg.duration_s else math.inf
        while self.running and time.monotonic() < end:
            try:
                # 20 ms slices: housekeeping cadence when idle, and how long a stop can take
                ready, _, _ = select.select([self.link], [], [], 0.02)
            except InterruptedError:
                continue
            if ready:
                for data, _addr in self.link.receive():
                    # the per-tick message: fast path (verified when the link signs)
                    odom = decode_odometry(data, self.link.signing)
                    if odom is not None:
                        src = source(data)
                        if src == self._plant_id:
                            self.on_odometry(odom)
                            continue
                        if src == self._payload_id:
                            self.payload_feed.on_odometry(odom)
                            continue
                    if skippable(data, HANDLED_IDS):   # a stream we do not read: no decode
                        continue
                    for msg in self.link.parse(data):
                        if msg is not None and msg.get_type() != "BAD_DATA":
                            try:
                                self.handle(msg)
                            except Exception:   # a bug must not stop the node; it is logged
                                log.exception("handling %s failed", msg.get_type())
            self.housekeeping(idle=not ready)

    def close(self) -> None:
        self._save_memory()
        self.link.close()
