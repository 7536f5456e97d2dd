"""Vehicle texts longer than STATUSTEXT's 50 characters arrive whole: the plant sends them in
MAVLink 2 chunks (id != 0, chunk_seq 0, 1, ...; PX4 src/modules/mavlink/streams/STATUSTEXT.hpp)
and `gcs` joins them (mavcore/statustext.py). And PX4's mode rules around Offboard, which the
plant keeps (commander/UserModeIntention.cpp: any mode while disarmed; the setpoint stream is
checked when arming, HealthAndArmingChecks/checks/modeCheck.cpp)."""
from __future__ import annotations

from helpers.link import MAV, command, result
from helpers.process import gcs

REFUSAL = "Switching to OFFBOARD is currently not possible: no offboard signal"


def _arm(peer) -> None:
    assert result(command(peer, MAV.MAV_CMD_COMPONENT_ARM_DISARM, 1)) == MAV.MAV_RESULT_ACCEPTED


def test_a_long_refusal_goes_out_in_chunks_pymavlink_reads(sitl_plant, mavlink_peer):
    peer = mavlink_peer(sitl_plant.gcs_url)
    _arm(peer)
    peer.mav.command_long_send(1, 1, MAV.MAV_CMD_DO_SET_MODE, 0, 1, 6, 0, 0, 0, 0, 0)
    chunks = []
    while (m := peer.wait(None, 2.0, lambda m: m.get_type() in ("STATUSTEXT", "COMMAND_ACK"))) \
            is not None and m.get_type() == "STATUSTEXT":
        chunks.append(m)
    assert m is not None and m.result == MAV.MAV_RESULT_TEMPORARILY_REJECTED
    ours = [c for c in chunks if c.id == chunks[-1].id]
    assert ours[-1].id != 0 and [c.chunk_seq for c in ours] == [0, 1], \
        [(c.id, c.chunk_seq, c.text) for c in chunks]
    assert len(ours[0].text) == 50 and len(ours[1].text) < 50
    assert "".join(c.text for c in ours) == REFUSAL


def test_gcs_prints_the_whole_reason_and_offboard_is_refused_at_arming_as_px4(sitl_plant):
    url = sitl_plant.gcs_url
    out = gcs("mode", "offboard", "--connect", url)         # disarmed: taken, as PX4
    assert out.returncode == 0 and "needs a setpoint stream" in out.stdout, out.stdout + out.stderr
    out = gcs("arm", "--connect", url)
    assert out.returncode == 1
    assert "Arming denied: no offboard signal" in out.stderr, out.stderr
    assert gcs("mode", "hold", "--connect", url).returncode == 0
    assert gcs("arm", "--connect", url).returncode == 0
    out = gcs("mode", "offboard", "--connect", url)         # armed: refused, with the reason
    assert out.returncode == 1
    assert out.stderr.strip().endswith(REFUSAL), out.stderr
