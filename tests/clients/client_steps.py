"""The step helpers the MAVSDK v4 client scripts share (tests/clients/mavsdk_*.py): a failed step,
the "-- ..." progress line, and the first telemetry item that satisfies a condition within a
time. Plain asyncio: a script imports it from its own directory."""
from __future__ import annotations

import asyncio
import contextlib


class StepFailed(Exception):
    """A flight step did not reach its condition in time."""


def log(text: str) -> None:
    print(f"-- {text}", flush=True)


async def first(subscription, predicate, timeout_s: float, what: str):
    """First item of a telemetry subscription satisfying predicate, within timeout_s."""
    async def scan():
        async with contextlib.aclosing(subscription) as updates:
            async for item in updates:
                if predicate(item):
                    return item
    try:
        return await asyncio.wait_for(scan(), timeout_s)
    except asyncio.TimeoutError:
        raise StepFailed(f"no {what} within {timeout_s} s") from None
