"""Unit: the plant's parameter table and store (mavcore.params.store, paramdefs).

Wire rules of PX4 and MAVSDK: INT32 travels bytewise in the float field (PX4
src/modules/mavlink/mavlink_parameters.cpp send_param; MAVSDK core/mavlink_parameter_client.cpp),
REAL32 as is, param_id at most 16 characters, PARAM_ERROR codes 1 (unknown), 2 (out of range),
7 (type mismatch).
"""
from __future__ import annotations

import math
import struct

import pytest

from sitl_plant.firmware.control.params import CONTROL_PARAMS
from mavcore.params.definitions import ParamDef
from mavcore.params.store import (MAV_PARAM_TYPE_INT32, MAV_PARAM_TYPE_REAL32,
                                  PARAM_ERROR_TYPE_MISMATCH, PARAM_ERROR_VALUE_OUT_OF_RANGE,
                                  ParamStore, decode_value, encode_value)
from sitl_plant.firmware.paramdefs import PLANT_PARAMS

WIDE_INT = ParamDef("T_WIDE_INT", "INT32", 0, -2**31, 2**31 - 1, "", "full INT32 range")
SMALL_INT = ParamDef("T_SMALL_INT", "INT32", 2, -5, 5, "", "small range")
REAL = ParamDef("T_REAL", "REAL32", 1.5, -10.0, 10.0, "m", "a float")


def bytewise(value: int) -> float:
    """What a PX4 peer puts in param_value for an INT32 (independent of the module's helper)."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def store() -> ParamStore:
    return ParamStore((REAL, SMALL_INT, WIDE_INT))


# ---- wire encoding -------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0, 1, -1, -5, 250, 100000, 2**24 + 1, 2**31 - 1, -2**31])
def test_int32_goes_bytewise_and_comes_back(value):
    wire = encode_value(WIDE_INT, value)
    assert struct.pack("<f", wire) == struct.pack("<i", value)
    assert decode_value(WIDE_INT, wire, MAV_PARAM_TYPE_INT32) == value


def test_small_ints_are_not_sent_as_their_float_value():
    # bytewise 1 is a denormal (1.4e-45), not 1.0: a client decoding it as a float would be wrong
    assert encode_value(SMALL_INT, 1) != 1.0
    assert encode_value(SMALL_INT, 1) == bytewise(1)


@pytest.mark.parametrize("value", [0.0, -3.25, 9.999, 1e-6])
def test_real32_is_sent_as_is(value):
    assert encode_value(REAL, value) == value
    assert decode_value(REAL, value, MAV_PARAM_TYPE_REAL32) == value


@pytest.mark.parametrize("pdef, wire_type", [(REAL, MAV_PARAM_TYPE_INT32),
                                             (SMALL_INT, MAV_PARAM_TYPE_REAL32),
                                             (SMALL_INT, 5), (REAL, 8)])
def test_wrong_wire_type_is_a_type_mismatch(pdef, wire_type):
    with pytest.raises(ValueError) as exc:
        decode_value(pdef, 1.0, wire_type)
    assert exc.value.args[1] == PARAM_ERROR_TYPE_MISMATCH


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_real_is_out_of_range(value):
    with pytest.raises(ValueError) as exc:
        decode_value(REAL, value, MAV_PARAM_TYPE_REAL32)
    assert exc.value.args[1] == PARAM_ERROR_VALUE_OUT_OF_RANGE


# ---- the store -----------------------------------------------------------------------------
def test_indices_are_sorted_by_name_and_wire_tuple_is_complete():
    s = store()
    assert s.names == ["T_REAL", "T_SMALL_INT", "T_WIDE_INT"]
    assert len(s) == 3
    name, value, ptype, count, index = s.wire("T_SMALL_INT")
    assert (name, ptype, count, index) == (b"T_SMALL_INT", MAV_PARAM_TYPE_INT32, 3, 1)
    assert value == bytewise(2)
    assert s.wire("T_REAL")[1:] == (1.5, MAV_PARAM_TYPE_REAL32, 3, 0)


@pytest.mark.parametrize("name, value", [("T_SMALL_INT", 6), ("T_SMALL_INT", -6),
                                         ("T_REAL", 10.5), ("T_REAL", math.nan),
                                         ("T_REAL", -math.inf)])
def test_out_of_range_or_nan_is_refused_without_change(name, value):
    s = store()
    before, version = s[name], s.version
    with pytest.raises(ValueError) as exc:
        s.set(name, value)
    assert exc.value.args[1] == PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert s[name] == before and s.version == version


def test_unknown_name_raises_key_error():
    with pytest.raises(KeyError):
        store().set("NOPE", 1.0)


def test_version_bumps_only_on_a_change():
    s = store()
    v0 = s.version
    s.set("T_REAL", 1.5)            # same as the default
    assert s.version == v0
    s.set("T_REAL", 2.0)
    assert s.version == v0 + 1 and s["T_REAL"] == 2.0
    s.set("T_REAL", 2.0)
    assert s.version == v0 + 1
    s.set("T_SMALL_INT", -5)
    assert s.version == v0 + 2 and s["T_SMALL_INT"] == -5


def test_overrides_apply_and_are_range_checked():
    assert ParamStore((REAL,), {"T_REAL": -2.0})["T_REAL"] == -2.0
    with pytest.raises(ValueError):
        ParamStore((REAL,), {"T_REAL": 11.0})
    with pytest.raises(KeyError):
        ParamStore((REAL,), {"UNKNOWN": 1.0})


def test_declaring_a_parameter_twice_is_an_error():
    with pytest.raises(ValueError, match="declared twice"):
        ParamStore((REAL, SMALL_INT, REAL))


# ---- declarations --------------------------------------------------------------------------
def test_paramdef_refuses_long_names_bad_defaults_and_fractional_int_defaults():
    with pytest.raises(ValueError):
        ParamDef("A" * 17, "REAL32", 0.0, 0.0, 1.0, "", "")
    with pytest.raises(ValueError):
        ParamDef("X", "REAL32", 2.0, 0.0, 1.0, "", "")
    with pytest.raises(ValueError):
        ParamDef("X", "INT32", 0.5, 0.0, 1.0, "", "")


def test_a_flag_is_an_int32_in_0_1_declared_boolean():
    on = ParamDef.flag("T_FLAG", True, "a switch")
    assert on == ParamDef("T_FLAG", "INT32", 1, 0, 1, "", "a switch", boolean=True)
    assert ParamDef.flag("T_FLAG", False, "a switch").default == 0
    assert not SMALL_INT.boolean and not REAL.boolean


@pytest.mark.parametrize("args", [("REAL32", 0.0, 0.0, 1.0), ("INT32", 0, 0, 2),
                                  ("INT32", 0, -1, 1)])
def test_a_boolean_must_be_an_int32_in_0_1(args):
    with pytest.raises(ValueError, match="boolean"):
        ParamDef("T_FLAG", *args, "", "", boolean=True)


@pytest.mark.parametrize("value", [0, 1])
def test_a_flag_travels_as_an_int32_bytewise(value):
    flag = ParamDef.flag("T_FLAG", True, "a switch")
    s = ParamStore((flag,))
    s.set("T_FLAG", float(value))
    pid, wire, ptype, count, index = s.wire("T_FLAG")
    assert (pid, ptype, count, index) == (b"T_FLAG", MAV_PARAM_TYPE_INT32, 1, 0)
    assert wire == bytewise(value)
    assert decode_value(flag, bytewise(value), MAV_PARAM_TYPE_INT32) == value
    with pytest.raises(ValueError) as exc:
        s.set("T_FLAG", 2.0)
    assert exc.value.args[1] == PARAM_ERROR_VALUE_OUT_OF_RANGE


ALL_DEFS = PLANT_PARAMS + tuple(CONTROL_PARAMS)


def test_the_plants_booleans_are_declared_as_such():
    assert {p.name for p in ALL_DEFS if p.boolean} == {"SYS_FAILURE_EN"}
    flag = next(p for p in ALL_DEFS if p.name == "SYS_FAILURE_EN")
    assert (flag.type, flag.default, flag.min, flag.max) == ("INT32", 1, 0, 1)


@pytest.mark.parametrize("pdef", ALL_DEFS, ids=lambda d: d.name)
def test_every_declared_parameter_fits_the_wire(pdef):
    assert 0 < len(pdef.name) <= 16 and pdef.name.isascii() and pdef.name == pdef.name.upper()
    assert pdef.type in ("INT32", "REAL32")
    assert pdef.min <= pdef.default <= pdef.max
    if pdef.type == "INT32":
        assert -2**31 <= pdef.min and pdef.max <= 2**31 - 1


def test_plant_and_control_tables_together_declare_each_name_once():
    assert len(ParamStore(ALL_DEFS)) == len(ALL_DEFS)


@pytest.mark.parametrize("name, default", [("MIS_TAKEOFF_ALT", 2.5), ("RTL_RETURN_ALT", 60.0),
                                           ("MPC_XY_CRUISE", 5.0), ("COM_OF_LOSS_T", 1.0),
                                           ("COM_OBL_RC_ACT", 0), ("NAV_RCL_ACT", 2),
                                           ("COM_DISARM_LAND", 2.0),
                                           ("COM_DISARM_PRFLT", 10.0),
                                           ("COM_FAIL_ACT_T", 5.0)])
def test_defaults_clients_rely_on_are_px4s(name, default):
    assert ParamStore(ALL_DEFS)[name] == default


def test_reset_to_start_restores_defaults_and_the_components_own_overrides():
    defs = [ParamDef("A_REAL", "REAL32", 0.25, 0.0, 10.0, "m", "a"),
            ParamDef("B_INT", "INT32", 3, 0, 9, "", "b"),
            ParamDef("C_REAL", "REAL32", 1.0, 0.0, 10.0, "s", "c")]
    store = ParamStore(defs, {"C_REAL": 2.5})      # as a command line's --set
    store.set("A_REAL", 7.0)
    store.set("B_INT", 8)
    store.set("C_REAL", 9.0)
    version = store.version
    assert store.reset_to_start() == 3 and store.version == version + 1
    assert (store["A_REAL"], store["B_INT"], store["C_REAL"]) == (0.25, 3.0, 2.5)
    assert store.reset_to_start() == 0 and store.version == version + 1   # nothing to do
