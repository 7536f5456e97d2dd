"""UDP MAVLink links of the plant, as PX4 SITL sets them up, and routing between them.

Each link binds its own port and sends from that bound socket (PX4 px4-rc.mavlink), to a default
remote until it hears a peer, then to the peer it heard (PX4 mavlink_receiver.cpp adopts the first
peer; on localhost at once). Each link has its own sequence numbers and its own parser.

Routing follows the MAVLink routing rules (mavlink.io/en/guide/routing.html): a message addressed
to a system/component seen on another link is forwarded there unchanged; broadcasts go to every
other link; nothing goes back out of the link it came from; messages for the plant itself (sysid,
compid 1) are not forwarded.

Signing (mavcore/signing.py, `Link.enable_signing`): one signing state per link, shared by its
encoders and its parser, so everything the link originates is signed with its link id and one
increasing timestamp, and every frame it reads is checked. A refused frame (unsigned where the
link's policy does not allow it, a wrong signature, a replayed timestamp) is never handed on:
it is counted in `signing_refused` and reported once through `on_refused`. Nor does a datagram
that is not signed with the key make a signed link adopt its sender as the peer.
"""
from __future__ import annotations

import logging
import socket
from typing import Callable, NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from mavcore import signing

log = logging.getLogger("sitl_plant.links")


class Endpoint(NamedTuple):
    host: str
    port: int

    @classmethod
    def parse(cls, text: str, default_host: str = "127.0.0.1") -> "Endpoint":
        """'HOST:PORT' or 'PORT'. Raises ValueError naming the expected form."""
        host, _, port = text.rpartition(":")
        try:
            value = int(port)
        except ValueError:
            raise ValueError(f"bad endpoint {text!r}: expected HOST:PORT or PORT") from None
        if not 0 <= value < 65536:
            raise ValueError(f"bad endpoint {text!r}: port must be 0..65535 (0: any free port)")
        return cls(host or default_host, value)


# A deferred batch never exceeds this size: under a 1500-byte Ethernet MTU with the IP and UDP
# headers, so a batch is never fragmented on a real network.
DATAGRAM_MAX_BYTES = 1200


class Link:
    """One UDP link: a bound socket, a remote, an encoder (own sequence) and a parser."""

    def __init__(self, name: str, bind: Endpoint, remote: Endpoint, sysid: int, compid: int,
                 batch_streams: bool = False):
        self.name = name
        self.batch_streams = batch_streams   # stream messages may be deferred (defer / flush)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.bind = Endpoint(*self.sock.getsockname())
        self.remote = (remote.host, remote.port)
        self.peer_heard = False
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.parser = self._new_parser()
        self.tx_errors = 0
        self._pending = bytearray()   # deferred frames (defer / flush)
        self._encoders: dict[int, mavlink.MAVLink] = {compid: self.mav}
        self.signing_refused = 0      # frames refused by the signing checks
        self.on_refused: Callable[["Link", int], None] | None = None   # (link, message id)

    def _new_parser(self) -> "mavlink.MAVLink":
        parser = signing.Parser(None)
        parser.robust_parsing = True
        parser.signing = self.mav.signing
        return parser

    @property
    def signing(self) -> "mavlink.MAVLinkSigning":
        """The link's signing state (secret_key None: not signed), for mavcore.fastcodec."""
        return self.mav.signing

    def enable_signing(self, secret: bytes, link_id: int, timestamp: int = 0,
                       allow_unsigned: Callable[[int], bool] | None = None,
                       streams: dict | None = None) -> None:
        """Sign everything this link sends from now on and accept only frames signed with
        secret, except unsigned ones allow_unsigned(message id) admits (None: none). streams:
        the stream timestamps, shared by a process's links so a frame cannot be replayed on
        another link (PX4's global signing streams)."""
        def allow(_mav, msg_id: int) -> bool:
            if allow_unsigned is not None and allow_unsigned(msg_id):
                return True
            self.signing_refused += 1
            if self.on_refused is not None:
                self.on_refused(self, msg_id)
            return False

        state = signing.Signing(secret, link_id, timestamp, streams, allow)
        self.mav.signing = self.parser.signing = state
        for enc in self._encoders.values():
            enc.signing = state

    def disable_signing(self) -> None:
        """Back to unsigned frames, every frame accepted (SETUP_SIGNING with a blank key)."""
        state = mavlink.MAVLinkSigning()
        self.mav.signing = self.parser.signing = state
        for enc in self._encoders.values():
            enc.signing = state

    def resigned(self, frame: bytes) -> bytes:
        """A frame this link sent, ready to be sent again: with a fresh signature when the
        link signs (the same timestamp twice is a replay to the receiver), else as it was."""
        return signing.resign(self.mav.signing, frame) if self.mav.signing.sign_outgoing \
            else frame

    def encoder(self, compid: int) -> "mavlink.MAVLink":
        """This link's encoder for another component of the same system (the plant's payload,
        mavcore.wire.PAYLOAD_COMPID): its own sequence numbers, as every MAVLink component has
        (a receiver counts losses per system and component)."""
        enc = self._encoders.get(compid)
        if enc is None:
            enc = self._encoders[compid] = mavlink.MAVLink(None, srcSystem=self.mav.srcSystem,
                                                           srcComponent=compid)
            enc.signing = self.mav.signing
        return enc

    def send_as(self, compid: int, msg) -> None:
        """send(msg) from component compid of this system (encoder(compid))."""
        enc = self.encoder(compid)
        self.send_bytes(msg.pack(enc))
        enc.seq = (enc.seq + 1) & 0xFF

    def fileno(self) -> int:
        return self.sock.fileno()

    def send(self, msg) -> None:
        """Pack with this link's encoder and send; the link's sequence number advances per
        message, as PX4's per-channel seq (pymavlink's pack alone does not advance it)."""
        mav = self.mav
        self.send_bytes(msg.pack(mav))
        mav.seq = (mav.seq + 1) & 0xFF

    def send_own_frame(self, frame: bytes) -> None:
        """Send a frame packed elsewhere with this link's encoder state (mavcore.fastcodec)."""
        self.send_bytes(frame)
        self.mav.seq = (self.mav.seq + 1) & 0xFF

    def defer(self, msg) -> None:
        """Pack msg and queue it for the next datagram (PX4 also fills one UDP datagram with
        several messages per loop). Used for stream messages while the simulation runs faster
        than real time: one datagram per flush instead of one per message spares the receiver
        a wake-up per message (at 40x real time the GCS's 50 Hz streams are ~2000 messages a
        second). Any immediate send flushes the queue first, so order and seq stay intact."""
        mav = self.mav
        frame = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        if len(self._pending) + len(frame) > DATAGRAM_MAX_BYTES:
            self.flush()
        self._pending += frame

    def flush(self) -> None:
        """Send the queued messages (if any) as one datagram."""
        if self._pending:
            buf, self._pending = bytes(self._pending), bytearray()
            self._sendto(buf)

    def send_bytes(self, buf: bytes) -> None:
        """Send one datagram now (after any queued batch, so the order on the wire holds)."""
        if self._pending:
            self.flush()
        self._sendto(buf)

    def _sendto(self, buf: bytes) -> None:
        try:
            self.sock.sendto(buf, self.remote)
        except OSError as exc:  # nobody listening (ICMP refused) is normal for UDP
            self.tx_errors += 1
            if self.tx_errors == 1:
                log.debug("%s: send to %s failed: %s", self.name, self.remote, exc)

    def receive(self) -> list[tuple[bytes, tuple[str, int]]]:
        """Every datagram waiting on the socket, with its source address."""
        out = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return out
            except OSError:  # ICMP port unreachable reported on a later recv
                continue
            if (not self.peer_heard or addr != self.remote) and self._may_adopt(data):
                if addr != self.remote:
                    log.info("%s: peer %s:%d", self.name, *addr)
                self.remote = addr
                self.peer_heard = True
            out.append((data, addr))

    def _may_adopt(self, data: bytes) -> bool:
        """Whether the sender of data may become the peer: the first one always; once a peer
        is heard, on a signed link only a sender whose datagram is signed with the key (one
        hash, asked only of a datagram from a new address)."""
        state = self.mav.signing
        return not self.peer_heard or state.secret_key is None or \
            signing.signed_by(state, data)

    def parse(self, data: bytes) -> list:
        """Messages in one datagram; bad frames come back as BAD_DATA messages or None.

        A datagram that is exactly one MAVLink 2 frame (the normal case on UDP) is decoded
        directly, CRC checked, without pymavlink's byte-wise stream parser (5x faster)."""
        n = len(data)
        if n >= 12 and data[0] == 0xFD and n == 12 + data[1] + (13 if data[2] & 1 else 0):
            refused = self.signing_refused
            try:
                return [self.parser.decode(bytearray(data))]
            except Exception as exc:  # bad CRC, bad length, undecodable payload, signature
                if self.signing_refused != refused:   # counted by the signing policy
                    return []
                log.debug("%s: bad frame: %s", self.name, exc)
                return [None]
        refused = self.signing_refused
        try:
            msgs = self.parser.parse_buffer(data) or []
        except Exception as exc:  # pymavlink raises on some malformed input despite robust mode
            log.debug("%s: parse error %s", self.name, exc)
            self.parser = self._new_parser()
            return [None]
        if self.signing_refused != refused:   # refused frames come back as BAD_DATA: drop them
            msgs = [m for m in msgs if not (m.get_type() == "BAD_DATA" and
                                            "signature" in str(getattr(m, "reason", "")))]
        return msgs

    def close(self) -> None:
        self.flush()
        self.sock.close()


class Router:
    """Forwarding between links by the MAVLink routing rules; the plant is (sysid, own_compid)."""

    def __init__(self, links: list[Link], sysid: int,
                 own_compid: int = mavlink.MAV_COMP_ID_AUTOPILOT1):
        self.links = links
        self.sysid = sysid
        self.own_compid = own_compid
        self.also_own: set[int] = set()   # other components of this system the process is
        self.seen: dict[tuple[int, int], Link] = {}

    def learn(self, msg, link: Link) -> None:
        key = (msg.get_srcSystem(), msg.get_srcComponent())
        if self.seen.get(key) is not link:
            self.seen[key] = link

    def route(self, msg, link: Link) -> bool:
        """Forward msg from link; return True if the plant itself should handle it."""
        tsys = getattr(msg, "target_system", 0) or 0
        tcomp = getattr(msg, "target_component", 0) or 0
        if tsys == self.sysid and (tcomp == self.own_compid or tcomp in self.also_own):
            return True
        buf = msg.get_msgbuf()
        if tsys == 0:
            for other in self.links:
                if other is not link:
                    other.send_bytes(buf)
            return True
        if tcomp == 0:
            sent = set()
            for (s, _c), other in self.seen.items():
                if s == tsys and other is not link and id(other) not in sent:
                    sent.add(id(other))
                    other.send_bytes(buf)
            return tsys == self.sysid
        target = self.seen.get((tsys, tcomp))
        if target is not None and target is not link:
            target.send_bytes(buf)
        return False


SendFn = Callable[[object], None]
