"""Acceptance: the plant routes MAVLink between its GCS link and its API link.

Rules (https://mavlink.io/en/guide/routing.html): a message addressed to a component is
forwarded only to the link where that component was seen; broadcasts go to every other link;
nothing goes back to the link it came from; a message addressed to the plant itself (1, 1) is
consumed, not forwarded. Peers: a pymavlink GCS (255, 190) on the GCS link and a fake companion
computer (1, 191) on the API link.
"""
from __future__ import annotations

from pymavlink import mavutil

MAV = mavutil.mavlink
GCS_ID, COMPANION_ID = (255, 190), (1, 191)


def companion_heartbeat(companion) -> None:
    companion.mav.heartbeat_send(MAV.MAV_TYPE_ONBOARD_CONTROLLER, MAV.MAV_AUTOPILOT_INVALID,
                                 0, 0, MAV.MAV_STATE_ACTIVE)


def test_routing_between_gcs_and_companion(sitl_plant, mavlink_peer):
    gcs = mavlink_peer(sitl_plant.gcs_url, *GCS_ID)
    companion = mavlink_peer(sitl_plant.api_url, *COMPANION_ID)

    companion_heartbeat(companion)   # a broadcast; also teaches the plant where (1, 191) is
    heartbeat = gcs.wait("HEARTBEAT", 3.0, src=COMPANION_ID)
    assert heartbeat is not None, "companion HEARTBEAT did not reach the GCS link"
    assert heartbeat.type == MAV.MAV_TYPE_ONBOARD_CONTROLLER

    # GCS -> companion: addressed to (1, 191), so forwarded to the API link only.
    gcs.mav.command_long_send(*COMPANION_ID, MAV.MAV_CMD_REQUEST_MESSAGE, 0,
                              MAV.MAVLINK_MSG_ID_HEARTBEAT, 0, 0, 0, 0, 0, 0)
    command = companion.wait("COMMAND_LONG", 3.0, src=GCS_ID,
                             predicate=lambda m: m.command == MAV.MAV_CMD_REQUEST_MESSAGE)
    assert command is not None, "COMMAND_LONG for (1, 191) did not reach the companion"
    assert (command.target_system, command.target_component) == COMPANION_ID

    companion.mav.command_ack_send(MAV.MAV_CMD_REQUEST_MESSAGE, MAV.MAV_RESULT_ACCEPTED,
                                   0, 0, *GCS_ID)
    ack = gcs.wait("COMMAND_ACK", 3.0, src=COMPANION_ID)
    assert ack is not None, "the companion's COMMAND_ACK did not reach the GCS"
    assert (ack.command, ack.result) == (MAV.MAV_CMD_REQUEST_MESSAGE, MAV.MAV_RESULT_ACCEPTED)

    # GCS -> plant (1, 1): answered by the plant, not forwarded to the companion.
    gcs.mav.command_long_send(1, 1, MAV.MAV_CMD_REQUEST_MESSAGE, 0,
                              MAV.MAVLINK_MSG_ID_HEARTBEAT, 0, 0, 0, 0, 0, 0)
    plant_ack = gcs.wait("COMMAND_ACK", 3.0,
                         predicate=lambda m: m.command == MAV.MAV_CMD_REQUEST_MESSAGE)
    assert plant_ack is not None, "the plant did not ack REQUEST_MESSAGE addressed to (1, 1)"
    leaked = companion.wait("COMMAND_LONG", 1.0, src=GCS_ID,
                            predicate=lambda m: m.target_component == 1)
    assert leaked is None, "a COMMAND_LONG for (1, 1) was forwarded to the API link"

    # Nothing returns to the link it came from.
    companion_heartbeat(companion)
    gcs.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, MAV.MAV_STATE_ACTIVE)
    assert gcs.wait(None, 1.5, src=GCS_ID) is None, "GCS traffic echoed back to the GCS link"
    assert companion.wait(None, 0.5, src=COMPANION_ID) is None, \
        "companion traffic echoed back to the API link"
