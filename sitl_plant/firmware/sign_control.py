"""MAVLink 2 signing on the plant's links, as PX4's MavlinkSignControl
(src/modules/mavlink/mavlink_sign_control.cpp) with its parameter MAV_SIGN_CFG
(src/modules/mavlink/mavlink_params.c); the frame-level work is mavcore/signing.py.

- The key: `--signing-key FILE` names the key file (PX4's MAVLINK_SECRET_FILE): the 32-byte
  secret and the 64-bit timestamp, as PX4 reads and writes it. A missing or empty file means
  "not provisioned": every message is accepted, nothing is signed, until a SETUP_SIGNING sets
  a key, which is then written to FILE. A key of zeros with timestamp 0 means signing off.
- With a key, every link signs everything it sends (PX4 sets MAVLINK_SIGNING_FLAG_SIGN_OUTGOING
  on every instance), each link with its own link id (the GCS link 0, the API link 1, as PX4's
  instance ids), and the stream timestamps are shared by both links, so a signed frame heard on
  one link cannot be replayed on the other (PX4's global_mavlink_signing_streams).
- Which unsigned (or wrongly signed) messages are accepted (`accept_unsigned`, PX4's):
  RADIO_STATUS, ADSB_VEHICLE and COLLISION always; then by MAV_SIGN_CFG: 0 all of them,
  1 only on a USB link, 2 none. The plant's links are UDP, as PX4 SITL's, never USB, so 1 and 2
  refuse the same. `--signing-key` sets MAV_SIGN_CFG to 1 at boot (PX4's default is 0, which
  signs but refuses nothing).
- SETUP_SIGNING is taken from any message that passed these checks (PX4 calls
  check_for_signing for every message its parser accepted): on an unprovisioned plant from
  anyone (MAVProxy's `signing setup PASSPHRASE` sends it unsigned, then signs), on a signed one
  only signed with the current key (or unsigned under MAV_SIGN_CFG 0). A key of zeros with
  timestamp 0 turns signing off. The key applies to both links at once.
- A refused frame is never handled, routed or acted on. It is counted with the plant's other
  refused input (NAMED_VALUE_INT RX_REJECT and SYS_STATUS.errors_comm, 1 Hz on every link), the
  first one on each link is explained in a STATUSTEXT to that link, and the log has the first
  and every hundredth (PX4 drops them silently; a count is what a person needs to see that a
  client is unsigned or has the wrong key).
"""
from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from mavcore.signing import UNSIGNED_ACCEPTED, SigningKey, read_key_file, write_key_file

if TYPE_CHECKING:
    from mavcore.link import Link
    from sitl_plant.simulator import Plant

log = logging.getLogger("sitl_plant.signing")

# MAV_SIGN_CFG (PX4 MavlinkSignControl::PROTO_SIGN)
SIGN_OPTIONAL, SIGN_NON_USB, SIGN_ALWAYS = 0, 1, 2


def _name(msg_id: int) -> str:
    cls = mavlink.mavlink_map.get(msg_id)
    return cls.msgname if cls is not None else f"message {msg_id}"


class SignControl:
    """The plant's signing: key, policy, SETUP_SIGNING, refused-frame accounting."""

    def __init__(self, plant: "Plant", key_file: str | None):
        self.p = plant
        self.key_file = key_file
        self.streams: dict = {}   # (link id, sysid, compid) -> newest timestamp, both links
        self.refused = 0
        self._told: set[str] = set()   # links already told by STATUSTEXT
        self.key = read_key_file(key_file, missing_ok=True) if key_file else None
        for link in plant.links:
            link.on_refused = self._on_refused
        if self.key is not None:
            self._apply(self.key)

    def accept_unsigned(self, msg_id: int) -> bool:
        """PX4's MavlinkSignControl::accept_unsigned on a non-USB link."""
        if msg_id in UNSIGNED_ACCEPTED:
            return True
        return self.p.params.values["MAV_SIGN_CFG"] == SIGN_OPTIONAL

    def _apply(self, key: SigningKey) -> None:
        for link_id, link in enumerate(self.p.links):
            link.enable_signing(key.secret, link_id, key.timestamp, self.accept_unsigned,
                                self.streams)

    def setup_signing(self, msg, link: "Link") -> None:
        """SETUP_SIGNING that passed the link's checks: the new key (or, all zeros with
        timestamp 0, signing off) for every link, written to the key file as PX4 does."""
        key = SigningKey(bytes(msg.secret_key), int(msg.initial_timestamp))
        if key.timestamp == 0 and not any(key.secret):
            self.key = None
            for each in self.p.links:
                each.disable_signing()
            text = "MAVLink signing disabled (SETUP_SIGNING with a blank key)"
        else:
            self.key = key
            self._apply(key)
            text = "MAVLink signing key set (SETUP_SIGNING)"
        if self.key_file:
            try:
                write_key_file(self.key_file, key)
            except OSError as exc:
                log.error("cannot write the signing key file %s: %s", self.key_file, exc)
        log.info("%s from %d/%d on the %s link", text, msg.get_srcSystem(),
                 msg.get_srcComponent(), link.name)
        self.p.say(link, mavlink.MAV_SEVERITY_INFO, text)

    def _on_refused(self, link: "Link", msg_id: int) -> None:
        self.refused += 1
        self.p.rx_rejected += 1
        if self.refused == 1 or self.refused % 100 == 0:
            log.warning("signing: refused an unsigned, wrongly signed or replayed %s on the %s "
                        "link (%d refused so far)", _name(msg_id), link.name, self.refused)
        if link.name not in self._told:
            self._told.add(link.name)
            self.p.say(link, mavlink.MAV_SEVERITY_WARNING,
                       f"Refused unsigned, wrongly signed or replayed {_name(msg_id)}: this "
                       f"vehicle requires MAVLink signing (MAV_SIGN_CFG "
                       f"{int(self.p.params.values['MAV_SIGN_CFG'])}); use its key")
