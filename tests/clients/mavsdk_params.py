"""MAVSDK (4.x native binding) parameter round trips against a PX4-like vehicle.

    python mavsdk_params.py udpin://0.0.0.0:14540

Prints one JSON object on the last stdout line with what each call returned (or the ParamResult
name it failed with), for the calling test to check; exits 0 if it got that far.
"""
from __future__ import annotations

import asyncio
import json
import sys

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.param import ParamAsync, ParamError

SET_FLOAT = ("MPC_XY_CRUISE", 3.25)   # float parameter the clients touch, value exact in float32
SET_INT = ("COM_OBL_RC_ACT", 1)       # int parameter, 1 = Hold on offboard loss


async def outcome(call):
    """The call's value, or {"error": ParamResult name}."""
    try:
        return await asyncio.wait_for(call, 15.0)
    except ParamError as exc:
        return {"error": exc.result.name}


async def run(url: str) -> dict:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise SystemExit("no autopilot discovered within 15 s")
        param = ParamAsync(drone)
        result = {
            "MIS_TAKEOFF_ALT": await outcome(param.get_param_float("MIS_TAKEOFF_ALT")),
            "SYS_FAILURE_EN": await outcome(param.get_param_int("SYS_FAILURE_EN")),
            "COM_OBL_RC_ACT": await outcome(param.get_param_int("COM_OBL_RC_ACT")),
            "int_as_float": await outcome(param.get_param_float("COM_OBL_RC_ACT")),
            "unknown": await outcome(param.get_param_float("NO_SUCH_PARAM")),
            "set_float": await outcome(param.set_param_float(*SET_FLOAT)),
            "set_int": await outcome(param.set_param_int(*SET_INT)),
        }
        for key in ("set_float", "set_int"):  # ParamResult on success, for JSON
            result[key] = getattr(result[key], "name", result[key])
        result["float_after"] = await outcome(param.get_param_float(SET_FLOAT[0]))
        result["int_after"] = await outcome(param.get_param_int(SET_INT[0]))
        all_params = await asyncio.wait_for(param.get_all_params(), 30.0)
        result["all_int"] = {p.name: p.value for p in all_params.int_params}
        result["all_float"] = {p.name: p.value for p in all_params.float_params}
        return result


def main() -> int:
    url = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
    print(json.dumps(asyncio.run(run(url))), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
