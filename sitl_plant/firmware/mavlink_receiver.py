"""The plant's MAVLink receiver: every incoming message the plant handles (commands with
truthful acks, parameters, offboard setpoints, SET_MODE, PING, ...), as PX4's MavlinkReceiver.

Every rejected input (unparseable frame, unknown message, non-finite or out-of-range field,
unknown command) is counted in plant.rx_rejected and logged; nothing here may raise into the loop.
Sources: PX4 src/modules/mavlink/mavlink_receiver.cpp, mavlink_parameters.cpp, commander/
Commander.cpp.
"""
from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink
from pymavlink.dialects.v20.common import (
    ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE, ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE,
    ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE, ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE,
    ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE, MAV_COMP_ID_ALL, MAV_FRAME_BODY_NED,
    MAV_FRAME_LOCAL_NED, POSITION_TARGET_TYPEMASK_AX_IGNORE, POSITION_TARGET_TYPEMASK_AY_IGNORE,
    POSITION_TARGET_TYPEMASK_AZ_IGNORE, POSITION_TARGET_TYPEMASK_FORCE_SET,
    POSITION_TARGET_TYPEMASK_VX_IGNORE, POSITION_TARGET_TYPEMASK_VY_IGNORE,
    POSITION_TARGET_TYPEMASK_VZ_IGNORE, POSITION_TARGET_TYPEMASK_X_IGNORE,
    POSITION_TARGET_TYPEMASK_Y_IGNORE, POSITION_TARGET_TYPEMASK_YAW_IGNORE,
    POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE, POSITION_TARGET_TYPEMASK_Z_IGNORE)

from mavcore.wire import (CMD_LOCKSTEP, CMD_RESET, CMD_RESET_ACC, CMD_SIM_INFO, FORCE_MAGIC,
                          MSG_ID_AVAILABLE_MODES, PAYLOAD_COMPID, PLANT_COMPID, sim_info_text)
from sitl_plant.firmware import commander as C
from mavcore.px4_mode import Mode
from mavcore.params.protocol import ParamRejected
from sitl_plant.firmware.setpoints import NAN, AttitudeSetpoint, RatesSetpoint, \
    TorqueSetpoint, TrajectorySetpoint
from sitl_plant.firmware.telemetry import BUILDERS, ON_REQUEST
from sitl_plant.firmware.vehicle_files import MESSAGES as VEHICLE_FILE_MESSAGES

if TYPE_CHECKING:
    from mavcore.link import Link
    from sitl_plant.simulator import Plant

log = logging.getLogger("sitl_plant.rx")

_FOR_US = (MAV_COMP_ID_ALL, PLANT_COMPID)   # target_component of a setpoint we fly
_IGNORE_POS = (POSITION_TARGET_TYPEMASK_X_IGNORE, POSITION_TARGET_TYPEMASK_Y_IGNORE,
               POSITION_TARGET_TYPEMASK_Z_IGNORE)
_IGNORE_VEL = (POSITION_TARGET_TYPEMASK_VX_IGNORE, POSITION_TARGET_TYPEMASK_VY_IGNORE,
               POSITION_TARGET_TYPEMASK_VZ_IGNORE)
_IGNORE_ACC = (POSITION_TARGET_TYPEMASK_AX_IGNORE, POSITION_TARGET_TYPEMASK_AY_IGNORE,
               POSITION_TARGET_TYPEMASK_AZ_IGNORE)


class Rejected(Exception):
    """Input refused: args = (reason, MAV_RESULT to ack with)."""


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


class MavlinkReceiver:
    def __init__(self, plant: "Plant"):
        self.p = plant
        self.by_type = {
            "COMMAND_LONG": self.command_long, "COMMAND_INT": self.command_int,
            "SET_MODE": self.set_mode, "PARAM_REQUEST_LIST": self.param_request_list,
            "PARAM_REQUEST_READ": self.param_request_read, "PARAM_SET": self.param_set,
            "PING": self.ping,
            "TIMESYNC": self.timesync, "SET_ATTITUDE_TARGET": self.set_attitude_target,
            "SET_POSITION_TARGET_LOCAL_NED": self.set_position_target,
            "SET_ACTUATOR_CONTROL_TARGET": self.set_actuator_control_target,
            "HEARTBEAT": None,   # MANUAL_CONTROL, HEARTBEAT: flight_modes_rx.register
            "SETUP_SIGNING": self.setup_signing,
        }
        self.by_type.update(dict.fromkeys(VEHICLE_FILE_MESSAGES, self.vehicle_files))
        # COMMAND_LONG / COMMAND_INT by command number; any other is acked UNSUPPORTED
        self.commands = {
            mavlink.MAV_CMD_COMPONENT_ARM_DISARM: self.cmd_arm_disarm,
            mavlink.MAV_CMD_DO_SET_MODE: self.cmd_do_set_mode,
            mavlink.MAV_CMD_NAV_TAKEOFF: self.cmd_nav_takeoff,
            mavlink.MAV_CMD_NAV_LAND: self.cmd_nav_land,
            mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: self.cmd_nav_return_to_launch,
            mavlink.MAV_CMD_DO_FLIGHTTERMINATION: self.cmd_do_flighttermination,
            mavlink.MAV_CMD_DO_REPOSITION: self.cmd_do_reposition,
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: self.cmd_set_message_interval,
            mavlink.MAV_CMD_REQUEST_MESSAGE: self.cmd_request_message,
            mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
                self.cmd_request_autopilot_capabilities,
            mavlink.MAV_CMD_GET_HOME_POSITION: self.cmd_get_home_position,
            mavlink.MAV_CMD_INJECT_FAILURE: self.cmd_inject_failure,
            CMD_RESET: self.cmd_reset,
            CMD_RESET_ACC: self.cmd_reset_acceleration,
            CMD_LOCKSTEP: self.cmd_lockstep,
            CMD_SIM_INFO: self.cmd_sim_info,
        }
        # MISSION_* (mission, fence, rally) and the mission commands: sitl_plant/mission_system.py
        for name in ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_LIST",
                     "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_CLEAR_ALL",
                     "MISSION_WRITE_PARTIAL_LIST", "MISSION_SET_CURRENT"):
            self.by_type[name] = self.mission_message
        self.commands.update({
            mavlink.MAV_CMD_MISSION_START: self.cmd_mission_start,
            mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: self.cmd_set_mission_current,
            mavlink.MAV_CMD_DO_PAUSE_CONTINUE: self.cmd_pause_continue,
            mavlink.MAV_CMD_DO_SET_HOME: self.cmd_set_home,
        })
        # MANUAL_CONTROL, RC_CHANNELS_OVERRIDE, FOLLOW_TARGET, GCS heartbeats, DO_ORBIT
        from sitl_plant.firmware.flight_modes_rx import register
        register(self)

    def setup_signing(self, msg, link) -> None:
        """SETUP_SIGNING that passed the signing checks (firmware/sign_control.py)."""
        self.p.signing.setup_signing(msg, link)

    def vehicle_files(self, msg, link) -> None:
        """LOG_* and FILE_TRANSFER_PROTOCOL: the vehicle's files (firmware/vehicle_files.py)."""
        self.p.files.handle(msg, link)

    # ---- dispatch ---------------------------------------------------------------------------
    def handle(self, msg, link: "Link") -> None:
        mtype = msg.get_type()
        if mtype in self.by_type:
            fn = self.by_type[mtype]
            if fn is not None:
                try:
                    fn(msg, link)
                except Rejected as exc:
                    self.p.reject(f"{mtype} from {msg.get_srcSystem()}/"
                                  f"{msg.get_srcComponent()}: {exc.args[0]}")
                except Exception:  # a bug must not stop the plant; it is logged and counted
                    log.exception("handler for %s failed", mtype)
                    self.p.reject(f"{mtype}: internal error")
        elif mtype == "BAD_DATA" or mtype.startswith("UNKNOWN"):
            self.p.reject(f"{link.name}: {mtype}")

    def ack(self, link: "Link", msg, command: int, result: int, progress: int = 0,
            result_param2: int = 0) -> None:
        link.send(link.mav.command_ack_encode(command, result, progress, result_param2,
                                              msg.get_srcSystem(), msg.get_srcComponent()))

    def _reset_ack(self, link, msg, command: int, result: int) -> None:
        """A trial reset's ack (31010, 31013): ACCEPTED carries in result_param2 the sim time
        (ms) it was done at (in lockstep: the period it was done in), so a peer knows which
        state is the first after it, whatever order its datagrams came in
        (docs/reliability.md)."""
        done_ms = self.p.sim_us // 1000 if result == mavlink.MAV_RESULT_ACCEPTED else 0
        self.ack(link, msg, command, result, result_param2=done_ms)

    # ---- commands ---------------------------------------------------------------------------
    def command_long(self, msg, link) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                  msg.param7)
        self._command(msg, link, msg.command, params)

    def command_int(self, msg, link) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x * 1e-7, msg.y * 1e-7,
                  msg.z)
        self._command(msg, link, msg.command, params)

    def _command(self, msg, link, command: int, prm: tuple) -> None:
        if msg.target_component == PAYLOAD_COMPID and self.p.payload is not None:
            self.p.payload_component.command(msg, link, command, prm)   # acked by component 169
            return
        fn = self.commands.get(command)
        if fn is None:
            self.p.reject(f"unsupported command {command}")
            self.ack(link, msg, command, mavlink.MAV_RESULT_UNSUPPORTED)
            return
        try:
            result = fn(prm, msg, link)
        except Rejected as exc:
            self.p.reject(f"command {command}: {exc.args[0]}")
            self.p.notify(C.SEVERITY_WARNING, f"Command {command} rejected: {exc.args[0]}")
            result = exc.args[1]
        if result is not None:
            self.ack(link, msg, command, result)

    @staticmethod
    def _need(value: float, name: str) -> float:
        if not math.isfinite(value):
            raise Rejected(f"{name} is {value}", mavlink.MAV_RESULT_DENIED)
        return value

    def cmd_arm_disarm(self, prm, msg, link):
        arm = self._need(prm[0], "param1 (arm)")
        if arm not in (0.0, 1.0):
            raise Rejected(f"param1 must be 0 or 1, got {arm:g}", mavlink.MAV_RESULT_DENIED)
        force = prm[1] == FORCE_MAGIC
        return self.p.commander.arm_disarm(arm == 1.0, force, self.p.sim_us, self.p.view())

    def cmd_do_set_mode(self, prm, msg, link):
        base = self._need(prm[0], "param1 (base mode)")
        if not int(base) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            raise Rejected("only custom modes (base_mode bit 0) are supported",
                           mavlink.MAV_RESULT_DENIED)
        main = self._need(prm[1], "param2 (main mode)")
        sub = prm[2] if math.isfinite(prm[2]) else 0
        return self.p.request_mode(Mode.from_main_sub(int(main), int(sub)))

    def cmd_nav_takeoff(self, prm, msg, link):  # p7 = AMSL altitude, NaN = default
        down = None
        if math.isfinite(prm[6]):
            down = -(prm[6] - self.p.geo.alt_mm * 1e-3)
            if down > -0.5:
                raise Rejected(f"takeoff altitude {prm[6]:g} m AMSL is below home + 0.5 m",
                               mavlink.MAV_RESULT_DENIED)
        return self.p.request_mode(Mode.AUTO_TAKEOFF, takeoff_down_m=down)

    def cmd_nav_land(self, prm, msg, link):
        return self.p.request_mode(Mode.AUTO_LAND)

    def cmd_nav_return_to_launch(self, prm, msg, link):
        return self.p.request_mode(Mode.AUTO_RTL)

    def cmd_do_flighttermination(self, prm, msg, link):
        if self._need(prm[0], "param1") > 0.5:
            return self.p.commander.terminate()
        return mavlink.MAV_RESULT_ACCEPTED

    def cmd_do_reposition(self, prm, msg, link):  # speed, -, -, yaw rad, lat, lon, alt
        return self.p.reposition(prm[4], prm[5], prm[6], prm[3], prm[0])

    def cmd_set_message_interval(self, prm, msg, link):
        msg_id = int(self._need(prm[0], "param1 (message id)"))
        interval = self._need(prm[1], "param2 (interval)")
        ok = self.p.streams[link.name].set_interval(msg_id, interval)
        return mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_FAILED

    def cmd_request_message(self, prm, msg, link):
        msg_id = int(self._need(prm[0], "param1 (message id)"))
        if msg_id == MSG_ID_AVAILABLE_MODES:   # param2: the mode index, 0 all (PX4's stream)
            return self.p.send_available_modes(prm[1], link)
        return self._request(msg_id, link)

    def cmd_request_autopilot_capabilities(self, prm, msg, link):
        return self._request(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, link)

    def cmd_get_home_position(self, prm, msg, link):
        return self._request(mavlink.MAVLINK_MSG_ID_HOME_POSITION, link)

    def _request(self, msg_id: int, link) -> int:
        builder = BUILDERS.get(msg_id) or ON_REQUEST.get(msg_id)
        if builder is None:
            return mavlink.MAV_RESULT_DENIED
        link.send(builder(self.p, link.mav))
        return mavlink.MAV_RESULT_ACCEPTED

    def cmd_inject_failure(self, prm, msg, link):
        if self.p.params["SYS_FAILURE_EN"] == 0:
            return mavlink.MAV_RESULT_DENIED
        unit = self._need(prm[0], "param1 (unit)")
        kind = self._need(prm[1], "param2 (type)")
        instance = prm[2] if math.isfinite(prm[2]) else 0.0
        return self.p.inject_failure(unit, kind, instance)

    def cmd_reset(self, prm, msg, link):  # N, E, D (m), yaw (rad), vN, vE, vD (m/s)
        if any(math.isinf(v) for v in prm):
            raise Rejected("reset values must be finite or NaN", mavlink.MAV_RESULT_DENIED)
        vals = [v if math.isfinite(v) else 0.0 for v in prm]
        if any(abs(v) > 50.0 for v in vals[4:]):
            raise Rejected("reset velocity above 50 m/s", mavlink.MAV_RESULT_DENIED)
        self._reset_ack(link, msg, CMD_RESET, self.p.reset(tuple(vals[:3]), vals[3],
                                                           tuple(vals[4:7])))

    def cmd_reset_acceleration(self, prm, msg, link):  # N, E, D (m/s^2)
        acc = tuple(self._need(v, f"param{i + 1} (acceleration)") for i, v in enumerate(prm[:3]))
        self._reset_ack(link, msg, CMD_RESET_ACC, self.p.reset_acceleration(acc))

    def cmd_lockstep(self, prm, msg, link):  # on/off, period (µs)
        enable = self._need(prm[0], "param1 (enable)")
        if enable == 0:
            self.p.lockstep.disable("peer request")
            return mavlink.MAV_RESULT_ACCEPTED
        period = prm[1] if math.isfinite(prm[1]) and prm[1] > 0 else 10000
        dt_us = self.p.physics_dt_us
        if period != int(period) or int(period) % dt_us or not dt_us <= period <= 1_000_000:
            raise Rejected(f"lockstep period {period:g} us must be a multiple of the physics "
                           f"step {dt_us} us, at most 1 s", mavlink.MAV_RESULT_DENIED)
        self.ack(link, msg, CMD_LOCKSTEP, mavlink.MAV_RESULT_ACCEPTED)
        self.p.lockstep.enable(link, int(period))
        return None

    def cmd_sim_info(self, prm, msg, link):
        """What this plant simulates, so that a ground station records what flew (not what it
        asked for): a STATUSTEXT to the asking link (mavcore.wire.sim_info_text), then the
        ack. The airframe and scenario as the plant was started with them (name or file), the
        scenario's seed in use, and whether lockstep runs."""
        p = self.p
        p.say(link, C.SEVERITY_INFO, sim_info_text(p.cfg.airframe, p.cfg.scenario,
                                                   p.scenario.seed, p.lockstep.active))
        return mavlink.MAV_RESULT_ACCEPTED

    # ---- modes ------------------------------------------------------------------------------
    def set_mode(self, msg, link) -> None:
        if msg.target_system not in (0, self.p.sysid):
            return
        if not msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            raise Rejected("SET_MODE without custom mode flag")
        self.p.request_mode(Mode.from_custom_mode(msg.custom_mode))

    # ---- parameters (mavcore.params.protocol) -----------------------------------
    def param_request_list(self, msg, link) -> None:
        self.p.param_protocol.request_list(msg, link)

    def param_request_read(self, msg, link) -> None:
        self._param(self.p.param_protocol.request_read, msg, link)

    def param_set(self, msg, link) -> None:
        self._param(self.p.param_protocol.set, msg, link)

    def _param(self, fn, msg, link) -> None:
        try:
            fn(msg, link)
        except ParamRejected as exc:
            if "outside" in exc.args[0]:
                self.p.notify(C.SEVERITY_WARNING, f"Param {exc.args[0]}")
            raise Rejected(exc.args[0]) from None

    # ---- misc -------------------------------------------------------------------------------
    def mission_message(self, msg, link) -> None:
        self.p.missions.handlers()[msg.get_type()](msg, link)

    def cmd_mission_start(self, prm, msg, link):
        return self.p.missions.cmd_mission_start(prm, msg, link)

    def cmd_set_home(self, prm, msg, link):
        return self.p.missions.cmd_set_home(prm, msg, link)

    def cmd_set_mission_current(self, prm, msg, link):
        return self.p.missions.cmd_set_mission_current(prm, msg, link)

    def cmd_pause_continue(self, prm, msg, link):
        return self.p.missions.cmd_pause_continue(prm, msg, link)

    def ping(self, msg, link) -> None:
        if msg.target_system == 0 and msg.target_component == MAV_COMP_ID_ALL:
            link.send(link.mav.ping_encode(msg.time_usec, msg.seq, msg.get_srcSystem(),
                                           msg.get_srcComponent()))

    def timesync(self, msg, link) -> None:
        if msg.tc1 == 0:
            link.send(link.mav.timesync_encode(self.p.time_usec * 1000, msg.ts1))

    # ---- offboard setpoints -----------------------------------------------------------------
    def _for_us(self, msg) -> bool:
        return msg.target_system in (0, self.p.sysid) and msg.target_component in _FOR_US

    def set_attitude_target(self, msg, link) -> None:
        if not self._for_us(msg):
            return
        mask = msg.type_mask
        thrust = self.p.last_thrust_norm
        if not mask & ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE:
            thrust = msg.thrust
            if not (math.isfinite(thrust) and 0.0 <= thrust <= 1.0):
                raise Rejected(f"thrust {thrust} outside 0..1")
        if not mask & ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE:
            q = tuple(msg.q)
            n = math.sqrt(sum(c * c for c in q))
            if not (_finite(*q) and n > 0.5):
                raise Rejected(f"attitude quaternion {q} is not finite/unit")
            q = (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
            ff = msg.body_yaw_rate if not mask & ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE \
                and math.isfinite(msg.body_yaw_rate) else 0.0
            sp = AttitudeSetpoint(q, thrust, ff)
        elif not mask & ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE and \
                not mask & ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE:
            rates = (msg.body_roll_rate, msg.body_pitch_rate, 0.0 if mask &
                     ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE else msg.body_yaw_rate)
            if not _finite(*rates):
                raise Rejected(f"body rates {rates} not finite")
            sp = RatesSetpoint(rates, thrust)
        else:
            raise Rejected(f"type_mask {mask:#x} selects neither attitude nor rates")
        self.p.offboard_setpoint(sp, msg.time_boot_ms * 1000)

    def set_position_target(self, msg, link) -> None:
        if not self._for_us(msg):
            return
        m = msg.type_mask
        if m & POSITION_TARGET_TYPEMASK_FORCE_SET:
            raise Rejected("force setpoints are not supported")

        def pick(bits, vals):
            out = tuple(NAN if m & b else v for b, v in zip(bits, vals))
            if any(math.isinf(v) for v in out):
                raise Rejected(f"infinite setpoint component {out}")
            return out
        pos = pick(_IGNORE_POS, (msg.x, msg.y, msg.z))
        vel = pick(_IGNORE_VEL, (msg.vx, msg.vy, msg.vz))
        acc = pick(_IGNORE_ACC, (msg.afx, msg.afy, msg.afz))
        yaw = NAN if m & POSITION_TARGET_TYPEMASK_YAW_IGNORE else msg.yaw
        yaw_rate = NAN if m & POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE else msg.yaw_rate
        if all(math.isnan(v) for v in pos + vel + acc):
            raise Rejected("no position, velocity or acceleration given")
        if msg.coordinate_frame == MAV_FRAME_BODY_NED:
            if not all(math.isnan(v) for v in pos):
                raise Rejected("position in BODY_NED frame is not supported")
            vel = self.p.body_yaw_to_ned(vel)
            acc = self.p.body_to_ned(acc)
        elif msg.coordinate_frame != MAV_FRAME_LOCAL_NED:
            raise Rejected(f"coordinate frame {msg.coordinate_frame} not supported")
        self.p.offboard_setpoint(TrajectorySetpoint(pos, vel, acc, yaw, yaw_rate),
                                 msg.time_boot_ms * 1000)

    def set_actuator_control_target(self, msg, link) -> None:
        if not self._for_us(msg) or msg.group_mlx != 0:
            return
        c = [0.0 if math.isnan(v) else v for v in msg.controls[:4]]
        if not (_finite(*c) and all(-1.0 <= v <= 1.0 for v in c[:3]) and 0.0 <= c[3] <= 1.0):
            raise Rejected(f"actuator controls {c} outside -1..1 (torque) / 0..1 (thrust)")
        self.p.offboard_setpoint(TorqueSetpoint((c[0], c[1], c[2]), c[3]), msg.time_usec)
