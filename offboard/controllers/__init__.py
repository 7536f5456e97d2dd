"""Offboard control laws (pure: no pymavlink, no sockets, no clock).

Every module of this package that defines ``LAWS`` (a tuple of ``Law`` records) is discovered
at import. A record declares the law's name, its fixed OFB_CTRL value, its factory
``factory(model_airframe, **gains) -> Controller`` and the capabilities it implements beyond
Controller (AttitudeController, LearningController: offboard/controllers/base.py). The registry
refuses a name or an OFB_CTRL value declared twice, and answers every question about a law from
the records, without building one:

    from offboard.controllers import REGISTRY, attitude_laws, make_controller
    ctrl = make_controller("smc", load_airframe("seed000"), lambda_pos_1_s=2.0)
    REGISTRY["smc"].ofb_ctrl, REGISTRY["sm_ailc"].learning, attitude_laws()
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Any, Callable, Iterable

from .base import (AttitudeCommand, AttitudeController, Controller, Gains,  # noqa: F401
                   Law, LearningController, PayloadController, TorqueCommand,
                   VehicleEstimate)

Factory = Callable[..., Controller]


def collect(laws: Iterable[tuple[str, Law]]) -> dict[str, Law]:
    """name -> Law from (module name, record) pairs; a name or an OFB_CTRL value declared
    twice raises RuntimeError naming both declarations."""
    found: dict[str, Law] = {}
    where: dict[str, str] = {}
    by_value: dict[int, str] = {}
    for module, rec in laws:
        if not isinstance(rec, Law):
            raise TypeError(f"{module}: LAWS holds {rec!r}, not a Law record")
        if rec.name in found:
            raise RuntimeError(f"control law {rec.name!r} registered twice ({where[rec.name]}, "
                               f"{module})")
        if rec.ofb_ctrl in by_value:
            raise RuntimeError(f"OFB_CTRL {rec.ofb_ctrl} declared by both "
                               f"{by_value[rec.ofb_ctrl]!r} and {rec.name!r} ({module})")
        found[rec.name], where[rec.name], by_value[rec.ofb_ctrl] = rec, module, rec.name
    return found


def _discover() -> dict[str, Law]:
    def records():
        for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
            module = importlib.import_module(f"{__name__}.{info.name}")
            for rec in getattr(module, "LAWS", ()):
                yield info.name, rec
    return collect(records())


REGISTRY: dict[str, Law] = _discover()
CONTROLLERS: dict[str, Factory] = {name: rec.factory for name, rec in REGISTRY.items()}
_BY_OFB_CTRL: dict[int, Law] = {rec.ofb_ctrl: rec for rec in REGISTRY.values()}


def law_named(name: str) -> Law:
    """The record of the law called name (unknown -> KeyError listing the known ones)."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown control law {name!r}; known: {sorted(REGISTRY)}") from None


def law_of_ofb_ctrl(value: int) -> Law:
    """The law whose OFB_CTRL value is value (none -> ValueError listing the values)."""
    try:
        return _BY_OFB_CTRL[value]
    except KeyError:
        raise ValueError(f"OFB_CTRL {value} is no control law; known: " + ", ".join(
            f"{v} {_BY_OFB_CTRL[v].name}" for v in sorted(_BY_OFB_CTRL))) from None


def laws_implementing(capability: type) -> list[str]:
    """Sorted names of the laws that declare capability (AttitudeController, ...)."""
    return sorted(n for n, rec in REGISTRY.items() if capability in rec.implements)


def attitude_laws() -> list[str]:
    """Sorted names of the laws that can fly an attitude test (they declare
    AttitudeController)."""
    return laws_implementing(AttitudeController)


def make_controller(name: str, model_airframe: Any, **gains: Any) -> Controller:
    """The law called name, built on model_airframe with gain overrides (unknown -> TypeError)."""
    return law_named(name).factory(model_airframe, **gains)


__all__ = ["REGISTRY", "CONTROLLERS", "Law", "law_named", "law_of_ofb_ctrl", "laws_implementing",
           "attitude_laws", "make_controller", "Controller", "AttitudeController",
           "LearningController", "PayloadController", "VehicleEstimate", "AttitudeCommand", "TorqueCommand", "Gains"]
