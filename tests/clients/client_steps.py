"""The step helpers the MAVSDK client scripts share (tests/clients/mavsdk_*.py, and the gRPC
wrapper's in tests/clients/grpc/): a failed step, the "-- ..." progress line, the first telemetry
item that satisfies a condition within a time, and the script's ending (its JSON line and PASS,
or FAIL and exit 1). Plain asyncio and json, no MAVSDK: both bindings' venvs import it, the
native scripts from their own directory, the gRPC ones from their parent."""
from __future__ import annotations

import asyncio
import contextlib
import json
import sys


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


def report(flight) -> int:
    """Run the coroutine flight; print its result as one JSON line and "PASS" (exit status 0),
    or "FAIL: reason" on stderr for a failed step (1)."""
    try:
        result = asyncio.run(flight)
    except StepFailed as exc:
        print(f"FAIL: {exc}", file=sys.stderr, flush=True)
        return 1
    print(json.dumps(result), flush=True)
    print("PASS", flush=True)
    return 0
