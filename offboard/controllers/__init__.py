"""Offboard control laws (pure: no pymavlink, no sockets, no clock).

Every module of this package that defines ``LAWS`` (name -> factory) is discovered at import;
``CONTROLLERS`` maps each law name to its factory ``factory(model_airframe, **gains) ->
Controller``. Records and the protocol are in ``base``; learners in ``learning``.

    from offboard.controllers import CONTROLLERS, make_controller
    ctrl = make_controller("smc", load_airframe("seed000"), lambda_pos_1_s=2.0)
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Any, Callable

from .base import (AttitudeCommand, Controller, Gains, TorqueCommand,  # noqa: F401
                   VehicleEstimate)

Factory = Callable[..., Controller]


def _discover() -> dict[str, Factory]:
    found: dict[str, Factory] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        for name, factory in getattr(module, "LAWS", {}).items():
            if name in found:
                raise RuntimeError(f"control law {name!r} registered twice ({info.name})")
            found[name] = factory
    return found


CONTROLLERS: dict[str, Factory] = _discover()


def make_controller(name: str, model_airframe: Any, **gains: Any) -> Controller:
    """The law called name, built on model_airframe with gain overrides (unknown -> TypeError)."""
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise KeyError(f"unknown control law {name!r}; known: {sorted(CONTROLLERS)}") from None
    return factory(model_airframe, **gains)


__all__ = ["CONTROLLERS", "make_controller", "Controller", "VehicleEstimate",
           "AttitudeCommand", "TorqueCommand", "Gains"]
