"""MAVSDK (4.x native binding) asks the vehicle to stop its HEARTBEAT, then checks it stays.

    python mavsdk_heartbeat_interval.py udpin://0.0.0.0:14540

Sends COMMAND_LONG MAV_CMD_SET_MESSAGE_INTERVAL(param1 = 0 HEARTBEAT, param2 = -1) through
MAVSDK's MavlinkDirect plugin (the command protocol with its retransmissions, as any MAVSDK
script would), then watches for 5 s. Prints one JSON object on the last stdout line: the ack's
result, the number of vehicle heartbeats seen after the ack, and whether MAVSDK still considers
the vehicle connected (it drops a system after 3 s without heartbeats).
"""
from __future__ import annotations

import asyncio
import json
import sys

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
from mavsdk.plugins.mavlink_direct import MavlinkMessage

WATCH_S = 5.0


async def count_heartbeats(direct: MavlinkDirectAsync, seen: list[int]) -> None:
    async for msg in direct.subscribe_message("HEARTBEAT"):
        if (msg.system_id, msg.component_id) == (1, 1):
            seen.append(1)


async def run(url: str) -> dict:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise SystemExit("no autopilot discovered within 15 s")
        direct = MavlinkDirectAsync(drone)
        fields = {"target_system": 1, "target_component": 1, "confirmation": 0,
                  "command": 511, "param1": 0, "param2": -1, "param3": 0, "param4": 0,
                  "param5": 0, "param6": 0, "param7": 0}
        ack = await asyncio.wait_for(direct.send_command(MavlinkMessage(
            message_name="COMMAND_LONG", target_system_id=1, target_component_id=1,
            fields_json=json.dumps(fields))), 15.0)
        result = json.loads(ack.fields_json).get("result") if ack.fields_json else None
        seen: list[int] = []
        watcher = asyncio.create_task(count_heartbeats(direct, seen))
        await asyncio.sleep(WATCH_S)
        watcher.cancel()
        return {"ack_result": result, "heartbeats": len(seen), "watch_s": WATCH_S,
                "connected": await drone.is_connected()}


def main() -> int:
    url = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
    print(json.dumps(asyncio.run(run(url))), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
