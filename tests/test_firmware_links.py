"""Unit: MAVLink routing between the plant's links (mavcore.link.Router).

Rules: mavlink.io/en/guide/routing.html and docs/architecture.md "Routing": a message for a
(sysid, compid) seen on another link goes there only; broadcasts (target system 0) are handled
and go to every other link; target component 0 goes to every other link that has seen that
system; nothing goes back to the link it came from; (sysid, 1) is the plant's own. Links are
fakes that record what they were asked to send; messages are real pymavlink messages.
"""
from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavcore.link import Endpoint, Router

PLANT_SYSID = 1


class FakeLink:
    def __init__(self, name: str):
        self.name = name
        self.sent: list[bytes] = []

    def send_bytes(self, buf: bytes) -> None:
        self.sent.append(buf)


def packed(msg, src: tuple[int, int]):
    """msg as received from src: packed (so get_msgbuf works) and parsed back."""
    mav = mavlink.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    parser = mavlink.MAVLink(None)
    return parser.parse_char(msg.pack(mav))


def heartbeat(src):
    return packed(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), src)


def command(target, src):
    return packed(mavlink.MAVLink_command_long_message(*target, 512, 0, 0, 0, 0, 0, 0, 0, 0),
                  src)


@pytest.fixture
def net():
    gcs, api, extra = FakeLink("gcs"), FakeLink("api"), FakeLink("extra")
    router = Router([gcs, api, extra], PLANT_SYSID)
    companion, gcs_id, other_gcs = (1, 191), (255, 190), (254, 190)
    for msg, link in ((heartbeat(companion), api), (heartbeat(gcs_id), gcs),
                      (heartbeat(other_gcs), extra)):
        router.learn(msg, link)
    return router, gcs, api, extra


def test_targeted_message_goes_only_to_the_link_that_saw_the_target(net):
    router, gcs, api, extra = net
    msg = command((1, 191), (255, 190))
    assert router.route(msg, gcs) is False, "not for the plant"
    assert api.sent == [msg.get_msgbuf()], "forwarded unchanged"
    assert gcs.sent == [] and extra.sent == []


def test_message_for_an_unseen_component_is_dropped(net):
    router, gcs, api, extra = net
    assert router.route(command((1, 100), (255, 190)), gcs) is False
    assert gcs.sent == api.sent == extra.sent == []


def test_broadcast_is_handled_and_forwarded_to_every_other_link(net):
    router, gcs, api, extra = net
    msg = command((0, 0), (255, 190))
    assert router.route(msg, gcs) is True
    assert api.sent == extra.sent == [msg.get_msgbuf()] and gcs.sent == []


def test_message_without_target_is_a_broadcast(net):
    router, gcs, api, extra = net
    msg = heartbeat((1, 191))
    assert router.route(msg, api) is True
    assert gcs.sent == extra.sent == [msg.get_msgbuf()] and api.sent == []


def test_system_wide_target_reaches_links_that_saw_that_system(net):
    router, gcs, api, extra = net
    msg = command((1, 0), (255, 190))
    assert router.route(msg, gcs) is True, "the plant is part of system 1"
    assert api.sent == [msg.get_msgbuf()], "companion (1, 191) lives on the API link"
    assert extra.sent == [] and gcs.sent == []
    other = command((254, 0), (1, 191))
    assert router.route(other, api) is False, "system 254 is not the plant"
    assert extra.sent == [other.get_msgbuf()] and gcs.sent == []


def test_nothing_goes_back_to_the_source_link(net):
    router, gcs, api, extra = net
    router.learn(heartbeat((1, 150)), api)
    router.route(command((1, 150), (1, 191)), api)      # both ends on the API link
    router.route(command((1, 0), (1, 191)), api)
    assert api.sent == []


def test_messages_for_the_plant_itself_are_not_forwarded(net):
    router, gcs, api, extra = net
    assert router.route(command((1, 1), (255, 190)), gcs) is True
    assert router.route(command((1, 1), (1, 191)), api) is True
    assert gcs.sent == api.sent == extra.sent == []


def test_a_component_that_moves_is_routed_to_its_new_link(net):
    router, gcs, api, extra = net
    router.learn(heartbeat((1, 191)), extra)
    msg = command((1, 191), (255, 190))
    router.route(msg, gcs)
    assert extra.sent == [msg.get_msgbuf()] and api.sent == []


@pytest.mark.parametrize("text, expected", [("14550", ("127.0.0.1", 14550)),
                                            ("0.0.0.0:18570", ("0.0.0.0", 18570)),
                                            ("localhost:0", ("localhost", 0))])
def test_endpoint_parse(text, expected):
    assert Endpoint.parse(text) == expected


@pytest.mark.parametrize("text", ["", "host:", "host:70000", "a:b", "-1"])
def test_endpoint_parse_refuses_bad_text(text):
    with pytest.raises(ValueError):
        Endpoint.parse(text)
