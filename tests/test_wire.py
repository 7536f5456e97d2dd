"""One wire vocabulary: the project's own MAVLink numbers are declared once (mavcore/wire.py) and
agree with pymavlink's names; everything else uses pymavlink's names.

The values are pinned twice: against pymavlink (a typo or a wrong USER_n fails) and as golden
numbers (docs/protocol.md and docs/architecture.md give them to users of other clients). Then a
static scan of every runtime package (ast, so strings and comments do not count) finds the
hand-written copies this replaced: MAV_RESULT/MAV_CMD/... constants, result and command literals,
compid literals, custom_mode bit twiddling outside mavcore/px4_mode.py, and commands dispatched
by method name.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavcore import px4_mode, wire

ROOT = Path(__file__).resolve().parent.parent
RUNTIME = ("mavcore", "sitl_plant", "offboard", "gcs_cli", "studies", "benchmarks")


# ---- the declared numbers ------------------------------------------------------------------
@pytest.mark.parametrize("ours, name", [
    ("CMD_RESET", "MAV_CMD_USER_1"), ("CMD_LOCKSTEP", "MAV_CMD_USER_2"),
    ("CMD_TRIAL", "MAV_CMD_USER_3"), ("CMD_RESET_ACC", "MAV_CMD_USER_4"),
    ("CMD_SIM_INFO", "MAV_CMD_USER_5"),
    ("PLANT_COMPID", "MAV_COMP_ID_AUTOPILOT1"),
    ("OFFBOARD_COMPID", "MAV_COMP_ID_ONBOARD_COMPUTER"),
    ("PAYLOAD_COMPID", "MAV_COMP_ID_WINCH"),
])
def test_wire_numbers_are_pymavlinks(ours, name):
    assert getattr(wire, ours) == getattr(mavlink, name)


def test_wire_numbers_golden():
    """The numbers users of other clients type (docs/protocol.md, docs/architecture.md)."""
    assert (wire.CMD_RESET, wire.CMD_LOCKSTEP, wire.CMD_TRIAL, wire.CMD_RESET_ACC,
            wire.CMD_SIM_INFO) == (31010, 31011, 31012, 31013, 31014)
    assert (wire.PLANT_COMPID, wire.OFFBOARD_COMPID) == (1, 191)
    assert (wire.ACT_LOAD, wire.ACT_START, wire.ACT_ABORT, wire.ACT_RESET_LEARNER,
            wire.ACT_STATUS) == (1, 2, 3, 4, 5)
    assert wire.MAV_RESULT_CANCELLED == 6    # MAVLink common.xml MAV_RESULT
    assert wire.FORCE_MAGIC == 21196         # MAVLink common.xml MAV_CMD_COMPONENT_ARM_DISARM


def test_sim_info_text_round_trips_names_paths_and_no_seed():
    text = wire.sim_info_text("my frames/quad.toml", "calm", None, True)
    assert text == "Simulation: airframe='my frames/quad.toml' scenario=calm seed=- lockstep=1"
    assert wire.parse_sim_info(text) == {"airframe": "my frames/quad.toml", "scenario": "calm",
                                         "seed": "-", "lockstep": "1"}
    assert wire.parse_sim_info(wire.sim_info_text("x500", "gusty", 3, False))["seed"] == "3"
    for other in ("Armed by external command", "Simulation: airframe=x500", "Simulation: '"):
        assert wire.parse_sim_info(other) is None


def test_cancelled_is_the_one_result_pymavlink_lacks():
    """wire declares MAV_RESULT_CANCELLED because pymavlink 2.4.50 has no name for 6; if a
    pymavlink has one it must be this one, with this value."""
    entry = mavlink.enums["MAV_RESULT"].get(wire.MAV_RESULT_CANCELLED)
    assert entry is None or entry.name == "MAV_RESULT_CANCELLED"
    assert getattr(mavlink, "MAV_RESULT_CANCELLED", wire.MAV_RESULT_CANCELLED) == \
        wire.MAV_RESULT_CANCELLED


def test_px4_mode_flags_are_pymavlinks():
    flags = {n: v for n, v in vars(px4_mode).items() if n.startswith("MAV_MODE_FLAG_")}
    assert len(flags) == 6
    for name, value in flags.items():
        assert value == getattr(mavlink, name), name


def test_gcs_result_names_come_from_pymavlink():
    from gcs_cli.connection import result_name
    assert [result_name(r) for r in range(7)] == [
        "ACCEPTED", "TEMPORARILY_REJECTED", "DENIED", "UNSUPPORTED", "FAILED", "IN_PROGRESS",
        "CANCELLED"]
    assert result_name(mavlink.MAV_RESULT_ENUM_END) == mavlink.MAV_RESULT_ENUM_END


# ---- the static scan -----------------------------------------------------------------------
# Names of hand-declared standard constants; the only ones allowed are listed in ALLOWED.
_STD_NAME = re.compile(r"^MAV_(RESULT|CMD|FRAME|STATE|MODE_FLAG|COMP_ID)(_\w+)?$")
_RESULT_WORDS = {"ACCEPTED", "TEMP_REJECTED", "TEMPORARILY_REJECTED", "DENIED", "UNSUPPORTED",
                 "FAILED", "IN_PROGRESS", "CANCELLED"}
ALLOWED = {
    # pymavlink 2.4.50 has no name for it (test_cancelled_is_the_one_result_pymavlink_lacks)
    ("mavcore/wire.py", "MAV_RESULT_CANCELLED"),
    # the GCS imports px4_mode without pymavlink's common dialect (test_px4_mode_flags_...)
    *(("mavcore/px4_mode.py", n) for n in vars(px4_mode) if n.startswith("MAV_MODE_FLAG_")),
}
# Helpers whose first argument(s) are a command number; pymavlink's encoders by argument index.
_SENDERS = {"command", "send_command", "command_long", "plant_command", "_command",
            "_command_int"}
_ENCODER_ARGS = {  # name -> indices of its arguments that are a compid, command, frame or result
    "command_long_send": (1, 2), "command_long_encode": (1, 2),
    "command_int_send": (1, 2, 3), "command_int_encode": (1, 2, 3),
    "command_ack_send": (0, 1), "command_ack_encode": (0, 1),
    "MAVLink_command_long_message": (1, 2),
}
_CMD_VALUES = set(mavlink.enums["MAV_CMD"]) - {mavlink.MAV_CMD_ENUM_END}


def _is_int(node) -> bool:
    return isinstance(node, ast.Constant) and type(node.value) is int


def _ints(node) -> bool:
    """An int literal, a tuple of them, a | of them or range(...)."""
    if _is_int(node):
        return True
    if isinstance(node, ast.Tuple):
        return bool(node.elts) and all(_ints(e) for e in node.elts)
    if isinstance(node, ast.BinOp):
        return _ints(node.left) and _ints(node.right)
    return isinstance(node, ast.Call) and getattr(node.func, "id", "") == "range"


def _name(node) -> str:
    return getattr(node, "attr", None) or getattr(node, "id", None) or ""


def _mentions_custom_mode(node) -> bool:
    return any(_name(n) == "custom_mode" for n in ast.walk(node)
               if isinstance(n, (ast.Attribute, ast.Name)))


def _is_compid(node) -> bool:
    """target_component, *compid*, or get_srcComponent()."""
    if isinstance(node, ast.Call):
        return _name(node.func) == "get_srcComponent"
    name = _name(node)
    return name == "target_component" or "compid" in name.lower()


def scan(source: str, path: str = "<snippet>") -> list[str]:
    """Wire literals in one module's source: ["path:line: what", ...]."""
    out = []

    def hit(node, what):
        out.append(f"{path}:{node.lineno}: {what}")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names = [t for tgt in targets for t in
                     (tgt.elts if isinstance(tgt, ast.Tuple) else [tgt])
                     if isinstance(t, ast.Name)]
            for t in names:
                if node.value is None or (path, t.id) in ALLOWED:
                    continue
                if (_STD_NAME.match(t.id) or t.id in _RESULT_WORDS) and _ints(node.value):
                    hit(node, f"{t.id} declared as a number: use pymavlink's name")
                elif _STD_NAME.match(t.id) and isinstance(node.value, ast.Dict) and \
                        any(_is_int(k) for k in node.value.keys):
                    hit(node, f"{t.id}: a table of a standard enum: use pymavlink's enums")
                elif "CMD" in t.id and _ints(node.value) and path != "mavcore/wire.py":
                    hit(node, f"{t.id}: a command number outside mavcore/wire.py")
        elif isinstance(node, ast.BinOp) and isinstance(node.op, (ast.RShift, ast.BitAnd)) \
                and _mentions_custom_mode(node) and not path.endswith("mavcore/px4_mode.py"):
            hit(node, "custom_mode decoded by hand: use Mode.from_custom_mode")
        elif isinstance(node, ast.FunctionDef):
            if re.fullmatch(r"cmd_\d+", node.name):
                hit(node, f"{node.name}: a command handler named by its number")
            args = node.args.args + node.args.kwonlyargs
            defaults = [None] * (len(node.args.args) - len(node.args.defaults)) + \
                node.args.defaults + node.args.kw_defaults
            for arg, default in zip(args, defaults):
                if default is not None and "compid" in arg.arg and _is_int(default):
                    hit(node, f"{arg.arg} defaults to compid {default.value}")
        elif isinstance(node, ast.Call):
            fname = _name(node.func)
            if fname == "getattr" and any(
                    isinstance(a, ast.JoinedStr) and a.values and
                    str(getattr(a.values[0], "value", "")).startswith("cmd_") for a in node.args):
                hit(node, "a command handler looked up by name: dispatch by a table")
            elif fname in _SENDERS:
                for a in node.args[:2]:
                    if _is_int(a) and (a.value in _CMD_VALUES or a.value >= 31000):
                        hit(node, f"{fname}({a.value}, ...): use the command's name")
            elif fname in _ENCODER_ARGS:
                for i in _ENCODER_ARGS[fname]:
                    if i < len(node.args) and _is_int(node.args[i]) and not any(
                            isinstance(a, ast.Starred) for a in node.args[:i]):
                        hit(node, f"{fname} argument {i} is the literal {node.args[i].value}")
        elif isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            literal = [s for s in sides if _is_int(s) or (
                isinstance(s, ast.Tuple) and s.elts and all(_is_int(e) for e in s.elts))]
            named = [s for s in sides if not _is_int(s) and not isinstance(s, ast.Tuple)]
            if literal and any(_name(s) in ("result", "command") or _is_compid(s)
                               for s in named):
                hit(node, "a result, command or compid compared with a literal")
    return out


def _runtime_modules() -> list[Path]:
    return sorted(p for pkg in RUNTIME for p in (ROOT / pkg).rglob("*.py"))


def test_scan_sees_the_runtime_packages():
    modules = _runtime_modules()
    assert len(modules) > 100
    assert {p.relative_to(ROOT).parts[0] for p in modules} == set(RUNTIME)


@pytest.mark.parametrize("snippet", [
    "MAV_RESULT_ACCEPTED = 0",
    "ACCEPTED, DENIED, FAILED = range(3)",
    "MAV_FRAME_LOCAL_NED = 1",
    "MAV_STATE_ACTIVE = 4",
    "MAV_MODE_FLAG_SAFETY_ARMED = 128",
    "MAV_COMP_ID_ONBOARD_COMPUTER = 191",
    "MAV_RESULT = {0: 'ACCEPTED', 2: 'DENIED'}",
    "RESET_CMD = 31010",
    "main = (hb.custom_mode >> 16) & 0xFF",
    "sub = msg.custom_mode >> 24",
    "def cmd_400(self, prm, msg, link): pass",
    "fn = getattr(self, f'cmd_{command}', None)",
    "vehicle.command(400, 1, 0)",
    "_command(gcs, 511, 32, 50000)",
    "self.plant_command(31010, 0, 0)",
    "link.mav.command_long_encode(sysid, 1, command, 0, *p)",
    "mav.command_long_send(1, 1, 176, 0, 1, 6, 0, 0, 0, 0, 0)",
    "link.mav.command_ack_encode(command, 3, 0, 0, s, c)",
    "if result != 0: pass",
    "if m.result == 5: pass",
    "if msg.command == 176: pass",
    "if m.get_srcComponent() == 191: pass",
    "ok = msg.target_component in (0, 1)",
    "def __init__(self, sysid: int = 1, compid: int = 191): pass",
])
def test_scan_finds_each_kind_of_wire_literal(snippet):
    """The scan would fail on every pattern it replaced (so its passing means something)."""
    assert scan(snippet), snippet


@pytest.mark.parametrize("snippet", [
    "if result != mavlink.MAV_RESULT_ACCEPTED: pass",
    "vehicle.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0)",
    "mode = Mode.from_custom_mode(hb.custom_mode)",
    "x = (msg_id >> 16) & 0xFF",
    "n = len(args) == 0",
])
def test_scan_leaves_named_values_alone(snippet):
    assert not scan(snippet), snippet


def test_no_wire_literals_in_the_runtime_packages():
    found = []
    for path in _runtime_modules():
        rel = path.relative_to(ROOT).as_posix()
        found += scan(path.read_text(), rel)
    assert not found, "\n".join(found)


def test_plant_commands_are_dispatched_by_a_table_of_command_numbers():
    """Every command the plant handles is a key of MavlinkReceiver.commands (pymavlink's or
    wire's number), each bound to a handler of the receiver."""
    from sitl_plant.firmware.mavlink_receiver import MavlinkReceiver
    receiver = MavlinkReceiver(plant=None)
    known = _CMD_VALUES | {wire.CMD_RESET, wire.CMD_LOCKSTEP, wire.CMD_RESET_ACC}
    assert set(receiver.commands) <= known
    assert {mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_CMD_DO_SET_MODE,
            wire.CMD_RESET, wire.CMD_RESET_ACC, wire.CMD_LOCKSTEP} <= set(receiver.commands)
    assert wire.CMD_TRIAL not in receiver.commands   # the offboard's, not the plant's
    assert all(fn.__self__ is receiver for fn in receiver.commands.values())
