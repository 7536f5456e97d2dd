"""A seeded UDP loss proxy between a client and one plant link, as MAVSDK's
mission_transfer_lossy test drops messages: each datagram is dropped with probability `loss`
in each direction, from a random.Random(seed), so a run is repeatable."""
from __future__ import annotations

import random
import select
import socket
import threading


class LossProxy:
    """Listens on 127.0.0.1:port (the client's side) and forwards to plant_port (the plant's
    link); the plant answers to the proxy, which forwards to the last client address."""

    def __init__(self, plant_port: int, loss: float, seed: int):
        self.loss = loss
        self.rng = random.Random(seed)
        self.client_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.client_side.bind(("127.0.0.1", 0))
        self.port = self.client_side.getsockname()[1]
        self.plant_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.plant_side.bind(("127.0.0.1", 0))
        self.plant = ("127.0.0.1", plant_port)
        self.client = None
        self.dropped = self.passed = 0
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        socks = [self.client_side, self.plant_side]
        while not self._stop:
            ready, _, _ = select.select(socks, [], [], 0.05)
            for s in ready:
                data, addr = s.recvfrom(65536)
                drop = self.rng.random() < self.loss
                if s is self.client_side:
                    self.client = addr
                    out, to = self.plant_side, self.plant
                else:
                    if self.client is None:
                        continue
                    out, to = self.client_side, self.client
                if drop:
                    self.dropped += 1
                else:
                    self.passed += 1
                    out.sendto(data, to)

    def close(self) -> None:
        self._stop = True
        self._thread.join(1.0)
        self.client_side.close()
        self.plant_side.close()
