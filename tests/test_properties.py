"""Property-based input tests (hypothesis): random field values for every message type the plant
and the offboard handle, random scenario expressions, random mission and study files, the
parameter encoding. The promise (docs/reliability.md, "Bad input"): no exception escapes a
handler, the vehicle's state stays finite, every command gets a truthful COMMAND_ACK, and a bad
file gets the reader's own error, never a traceback.

The plant and the offboard are built in-process on loopback sockets with ephemeral ports and their
handlers are called directly, so each example costs microseconds; the link-level versions
(tests/test_link_malformed.py, tests/test_heartbeat_invariant.py) send through real sockets.
"""
from __future__ import annotations

import json
import math
import os
import struct

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from mavcore.link import Endpoint  # noqa: E402
from mavcore.params.definitions import ParamDef  # noqa: E402
from mavcore.params.store import decode_value, encode_value  # noqa: E402

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])
RESULTS = {v for k, v in vars(mavlink).items() if k.startswith("MAV_RESULT_")} | {6}

FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32),
                   st.sampled_from([0.0, 1.0, -1.0, 1e9, -1e9, math.nan, math.inf]))


def _field(ftype: str, length: int):
    """A strategy for one pymavlink field of wire type ftype (array length length)."""
    if ftype == "char":
        return st.binary(max_size=length or 1)
    if ftype in ("float", "double"):
        base = FLOATS
    else:
        bits = int("".join(c for c in ftype if c.isdigit()) or 8)
        lo, hi = (0, 2 ** bits - 1) if ftype.startswith("uint") else \
            (-2 ** (bits - 1), 2 ** (bits - 1) - 1)
        base = st.integers(lo, hi)
    return st.lists(base, min_size=length, max_size=length) if length else base


def messages(name: str, **fixed):
    """Random instances of pymavlink's message class `name` (fields in fixed are set)."""
    cls = getattr(mavlink, f"MAVLink_{name.lower()}_message")
    fields = {}
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))   # both in wire order
    for fname, ftype in zip(cls.fieldnames, cls.fieldtypes):         # declaration order
        fields[fname] = st.just(fixed[fname]) if fname in fixed else \
            _field(ftype, lengths[fname])
    return st.builds(lambda kw: cls(**kw), st.fixed_dictionaries(fields))


# ---- the plant ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    from sitl_plant.simulator import Plant, PlantConfig
    any_port = Endpoint("127.0.0.1", 0)
    p = Plant(PlantConfig(gcs_bind=any_port, gcs_remote=Endpoint("127.0.0.1", 9),
                          api_bind=any_port, api_remote=Endpoint("127.0.0.1", 9),
                          root=str(tmp_path_factory.mktemp("root"))))
    yield p
    p.close()


class Recorder:
    """Wraps the plant's GCS link: every message the plant sends on it, decoded."""

    def __init__(self, link):
        self.link, self.sent = link, []
        self._send, self._send_as = link.send, link.send_as

    def __enter__(self):
        self.link.send = lambda msg: self.sent.append(msg)
        self.link.send_as = lambda compid, msg: self.sent.append(msg)
        return self

    def __exit__(self, *exc):
        self.link.send, self.link.send_as = self._send, self._send_as


def _handled(plant, msg, link):
    rejects = []
    reject = plant.reject
    plant.reject = lambda why: rejects.append(why)
    try:
        with Recorder(link) as rec:
            plant.receiver.handle(msg, link)
    finally:
        plant.reject = reject
    assert not [r for r in rejects if "internal error" in r], rejects
    return rec.sent


def _finite_state(plant) -> bool:
    s = plant.state
    return all(math.isfinite(x) for v in s for x in v)


PLANT_TYPES = ("SET_MODE", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "PING",
               "TIMESYNC", "SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_LOCAL_NED",
               "SET_ACTUATOR_CONTROL_TARGET", "MANUAL_CONTROL", "RC_CHANNELS_OVERRIDE",
               "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_LIST",
               "MISSION_REQUEST_INT", "MISSION_ACK", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT",
               "FOLLOW_TARGET", "FILE_TRANSFER_PROTOCOL", "LOG_REQUEST_LIST",
               "LOG_REQUEST_DATA", "LOG_ERASE")


@pytest.mark.parametrize("name", PLANT_TYPES)
def test_every_plant_handler_survives_random_fields(plant, name):
    link = plant.links[0]

    @SETTINGS
    @given(messages(name))
    def check(msg):
        _handled(plant, msg, link)
        plant.advance_to(plant.sim_us + 4000)
        assert _finite_state(plant)
    check()


@SETTINGS
@given(st.data())
def test_every_command_gets_one_truthful_ack(plant, data):
    known = list(plant.receiver.commands) + [mavlink.MAV_CMD_DO_ORBIT,
                                             mavlink.MAV_CMD_MISSION_START]
    command = data.draw(st.one_of(st.sampled_from(known), st.integers(0, 65535)))
    kind = data.draw(st.sampled_from(["COMMAND_LONG", "COMMAND_INT"]))
    msg = data.draw(messages(kind, command=command, target_system=1, target_component=1))
    link = plant.links[0]
    sent = _handled(plant, msg, link)
    acks = [m for m in sent if m.get_type() == "COMMAND_ACK" and m.command == command]
    assert len(acks) == 1 and acks[0].result in RESULTS, (command, sent)
    plant.advance_to(plant.sim_us + 4000)
    assert _finite_state(plant)


# ---- the offboard ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def node():
    from offboard.node import NodeConfig, OffboardNode
    n = OffboardNode(NodeConfig(bind=Endpoint("127.0.0.1", 0), plant=Endpoint("127.0.0.1", 9)))
    yield n
    n.close()


def _node_handles(node, msg) -> list:
    sent = []
    send = node.link.send
    node.link.send = lambda m: sent.append(m)
    try:
        node.handle(msg)
    finally:
        node.link.send = send
    return sent


@pytest.mark.parametrize("name", ["COMMAND_LONG", "COMMAND_INT", "PARAM_SET",
                                  "PARAM_REQUEST_READ", "PARAM_REQUEST_LIST", "HEARTBEAT",
                                  "COMMAND_ACK", "ODOMETRY"])
def test_every_offboard_handler_survives_random_fields(node, name):
    fixed = {"target_component": 191} if name in ("COMMAND_LONG", "COMMAND_INT",
                                                  "PARAM_SET", "PARAM_REQUEST_READ",
                                                  "PARAM_REQUEST_LIST") else {}

    @SETTINGS
    @given(messages(name, **fixed))
    def check(msg):
        msg._header.srcSystem, msg._header.srcComponent = 1, 1   # as from the plant
        sent = _node_handles(node, msg)
        if name.startswith("COMMAND_") and msg.target_component == 191:
            acks = [m for m in sent if m.get_type() == "COMMAND_ACK"]
            assert acks and all(a.result in RESULTS for a in acks), sent
    check()


# ---- scenario expressions ------------------------------------------------------------------------
ATOMS = ["t", "pi", "1", "0", "2.5", "-3", "1e308", "sin", "cos", "exp", "sqrt", "abs",
         "uniform", "normal", "(", ")", ",", "+", "-", "*", "/", "**", "%", "step", "x", "__import__"]


@SETTINGS
@given(st.lists(st.sampled_from(ATOMS), min_size=1, max_size=12).map(" ".join),
       st.floats(0.0, 100.0))
def test_an_expression_compiles_or_says_why_and_evaluates_to_a_float(text, t):
    from sitl_plant.environment.expr import Expression, ExpressionError
    try:
        expr = Expression(text)
    except ExpressionError as exc:
        assert str(exc)
        return
    try:
        value = expr(t, [])
    except (ZeroDivisionError, OverflowError, ValueError):
        return   # arithmetic a scenario asked for (1/0, exp(1e308)): the loader's runtime check
    assert isinstance(value, float)


# ---- files the GCS and the plant read -------------------------------------------------------------
JSONISH = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                                 st.floats(allow_nan=True), st.text(max_size=8)),
                       lambda kids: st.one_of(st.lists(kids, max_size=4),
                                              st.dictionaries(st.sampled_from(
                                                  ["fileType", "version", "mission", "items",
                                                   "geoFence", "rallyPoints", "points",
                                                   "polygons", "circles", "command", "params",
                                                   "frame", "type", "doJumpId",
                                                   "autoContinue", "AMSLAltAboveTerrain",
                                                   "Altitude", "AltitudeMode", "plannedHomePosition",
                                                   "polygon", "inclusion", "circle", "center",
                                                   "radius"]), kids, max_size=5)),
                       max_leaves=20)


@SETTINGS
@given(JSONISH)
def test_a_random_plan_file_is_read_or_refused_by_name(tmp_path, doc):
    from gcs_cli.mission_formats import MissionFormatError
    from gcs_cli.mission_plan import read_plan
    path = tmp_path / "m.plan"
    path.write_text(json.dumps({"fileType": "Plan", "version": 1, "mission": doc}))
    try:
        read_plan(path)
    except MissionFormatError as exc:
        assert "m.plan" in str(exc)


@SETTINGS
@given(st.lists(st.lists(st.one_of(st.integers(-5, 300), st.floats(allow_nan=True),
                                   st.text(alphabet="abc.-", max_size=3)),
                         min_size=0, max_size=13), max_size=5))
def test_a_random_waypoints_file_is_read_or_refused_by_name(tmp_path, rows):
    from gcs_cli.mission_formats import MissionFormatError, read_waypoints
    path = tmp_path / "m.waypoints"
    path.write_text("QGC WPL 110\n" + "\n".join("\t".join(map(str, r)) for r in rows))
    try:
        read_waypoints(path)
    except MissionFormatError as exc:
        assert "m.waypoints" in str(exc)


TOML_KEYS = ["name", "iterations", "controller", "traj", "airframe", "scenario", "grid",
             "random", "seed", "samples", "x", "values", "low", "high", "dist", "gains"]
TOML_VALUES = ["1", "-1", "0.5", "nan", "inf", '"smc"', '"lemniscate"', '"uniform"', "[1, 2]",
               "[]", '"x500"', "true", '"nope"']


@SETTINGS
@given(st.lists(st.tuples(st.sampled_from(["", "[base]\n", "[grid]\n", "[random.x]\n",
                                           "[[disturbance]]\n", "[payload]\n"]),
                          st.sampled_from(TOML_KEYS), st.sampled_from(TOML_VALUES)),
                max_size=8))
def test_random_study_scenario_and_airframe_files_are_refused_by_their_readers(tmp_path, parts):
    from gcs_cli.args import GcsError
    from gcs_cli.sweep_file import parse
    from mavcore.model.airframe import AirframeError, load_airframe
    from sitl_plant.environment.loader import ScenarioError, load_scenario
    text = "".join(f"{section}{key} = {value}\n" for section, key, value in parts)
    try:
        parse(text, "study.toml")
    except GcsError as exc:
        assert str(exc)
    path = tmp_path / "f.toml"
    path.write_text(text)
    for load, error in ((load_scenario, ScenarioError), (load_airframe, AirframeError)):
        try:
            load(path)
        except error as exc:
            assert str(exc)


# ---- the parameter encoding ----------------------------------------------------------------------
def _signalling_nan_bits(value: int) -> bool:
    """The INT32 values whose bytes are a float32 signalling NaN (exponent all ones, quiet bit
    clear, mantissa not 0): a C client sends them bytewise, but a Python float (pymavlink's
    param_value) quiets them, so they do not survive (found by this test; docs/reliability.md)."""
    bits = value & 0xFFFFFFFF
    return (bits >> 23) & 0xFF == 0xFF and not bits & 0x400000 and bits & 0x3FFFFF


@given(st.integers(-2 ** 31, 2 ** 31 - 1).filter(lambda v: not _signalling_nan_bits(v)))
@settings(max_examples=300, derandomize=True)
def test_int32_parameters_round_trip_bytewise(value):
    pdef = ParamDef("X_INT", "INT32", 0, -2 ** 31, 2 ** 31 - 1, "", "an int")
    wire = encode_value(pdef, value)
    assert struct.pack("<f", wire) == struct.pack("<i", value)   # bytewise, as PX4
    assert decode_value(pdef, wire, mavlink.MAV_PARAM_TYPE_INT32) == value


@given(st.floats(width=32, allow_nan=False, allow_infinity=False))
@settings(max_examples=300, derandomize=True)
def test_real32_parameters_round_trip(value):
    pdef = ParamDef("X_REAL", "REAL32", 0.0, -math.inf, math.inf, "", "a float")
    assert decode_value(pdef, encode_value(pdef, value), mavlink.MAV_PARAM_TYPE_REAL32) == value
