"""The MAVLink parameter protocol for one component, served from a ParamStore.

Shared by the plant (compid 1) and the offboard node (compid 191). PX4 behaviour
(src/modules/mavlink/mavlink_parameters.cpp): PARAM_VALUE for every read and change (a change is
broadcast on every link), the list paced a few per tick, PARAM_ERROR for an unknown name, a type
mismatch or an out-of-range value (codes 1, 7, 2), and no change then.
"""
from __future__ import annotations

from typing import Callable, Iterable

from mavcore.params.store import PARAM_ERROR_DOES_NOT_EXIST, ParamStore, decode_value


class ParamRejected(Exception):
    """A PARAM_* request that was answered with PARAM_ERROR; args[0] says why."""


def _name(param_id) -> str:
    name = param_id if isinstance(param_id, str) else param_id.decode(errors="replace")
    return name.rstrip("\x00")


class ParamProtocol:
    def __init__(self, store: ParamStore, links: Callable[[], Iterable],
                 per_pump: int = 10):
        self.store = store
        self.links = links          # every link a change is broadcast on
        self.per_pump = per_pump
        self.queues: dict[int, tuple[object, list[str]]] = {}

    def _value(self, link, name: str) -> None:
        link.send(link.mav.param_value_encode(*self.store.wire(name)))

    def _error(self, link, msg, name: str, index: int, code: int) -> None:
        link.send(link.mav.param_error_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                              name.encode()[:16], index, code))

    def request_list(self, msg, link) -> None:
        self.queues[id(link)] = (link, list(self.store.names))

    def request_read(self, msg, link) -> None:
        store, name = self.store, _name(msg.param_id)
        if msg.param_index >= 0:
            if msg.param_index >= len(store):
                self._error(link, msg, name, msg.param_index, PARAM_ERROR_DOES_NOT_EXIST)
                raise ParamRejected(f"no parameter index {msg.param_index}")
            name = store.names[msg.param_index]
        if name not in store.defs:
            self._error(link, msg, name, -1, PARAM_ERROR_DOES_NOT_EXIST)
            raise ParamRejected(f"unknown parameter {name!r}")
        self._value(link, name)

    def set(self, msg, link) -> str:
        """Apply a PARAM_SET; returns the name. Raises ParamRejected after PARAM_ERROR."""
        store, name = self.store, _name(msg.param_id)
        pdef = store.defs.get(name)
        if pdef is None:
            self._error(link, msg, name, -1, PARAM_ERROR_DOES_NOT_EXIST)
            raise ParamRejected(f"unknown parameter {name!r}")
        try:
            store.set(name, decode_value(pdef, msg.param_value, msg.param_type))
        except ValueError as exc:
            self._error(link, msg, name, store.index_of[name], exc.args[1])
            raise ParamRejected(exc.args[0]) from None
        for lnk in self.links():
            self._value(lnk, name)
        return name

    def pump(self) -> None:
        """Send the next few PARAM_VALUEs of every list in progress (call once per tick)."""
        for key in list(self.queues):
            link, names = self.queues[key]
            for name in names[:self.per_pump]:
                self._value(link, name)
            del names[:self.per_pump]
            if not names:
                del self.queues[key]
