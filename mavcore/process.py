"""What the `sitl-plant`, `offboard` and `gcs` processes share: endpoint arguments, CPU
pinning, a clean stop on SIGINT/SIGTERM, and a quiet exit when stdout's reader goes away."""
from __future__ import annotations

import argparse
import gc
import os
import signal
import sys

from mavcore.link import Endpoint


def endpoint_arg(text: str) -> Endpoint:
    """argparse type for [HOST:]PORT."""
    try:
        return Endpoint.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def pin_to_cpu(prog: str, cpu: int | None) -> bool:
    """Pin this process to cpu (None: leave it); False after printing why it could not."""
    if cpu is None:
        return True
    try:
        os.sched_setaffinity(0, {cpu})
        return True
    except (OSError, AttributeError, ValueError) as exc:
        print(f"{prog}: --cpu {cpu}: {exc} (CPUs here: {os.cpu_count()})", file=sys.stderr)
        return False


def stop_on_signals(node) -> None:
    """SIGINT and SIGTERM set node.running = False: the loop ends and the node closes cleanly."""
    def stop(_sig, _frame):
        node.running = False
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)


def run_loop(prog: str, loop) -> None:
    """Run the main loop; with $SITL_PROFILE_DIR set, under cProfile, written on exit to
    $SITL_PROFILE_DIR/<prog>-<pid>.prof (docs/benchmarks.md "Profiling a campaign")."""
    # Everything allocated so far (modules, airframe, parameters) lives until exit: freeze it out
    # of the cyclic collector, and collect the young generation less often. A tick allocates
    # hundreds of short-lived tuples and almost no cycles, and each collection's pass over the
    # heap costs cache a lockstep pair on one CPU cannot spare (campaign_8x20s: 4.5-5.0 s ->
    # 4.4 s, steadier; docs/benchmarks.md).
    gc.freeze()
    gc.set_threshold(50_000, 20, 100)
    out_dir = os.environ.get("SITL_PROFILE_DIR")
    if not out_dir:
        loop()
        return
    import cProfile
    prof = cProfile.Profile()
    try:
        prof.runcall(loop)
    finally:
        os.makedirs(out_dir, exist_ok=True)
        prof.dump_stats(os.path.join(out_dir, f"{prog}-{os.getpid()}.prof"))


EXIT_OUTPUT_CLOSED = 141   # 128 + SIGPIPE: a shell's status for a tool that SIGPIPE ended


def output_closed() -> int:
    """After a BrokenPipeError on stdout (its reader is gone, e.g. `| head`): point stdout at
    os.devnull, so that the interpreter's final flush does not raise again, and return 141, the
    status a shell reports for a Unix tool that SIGPIPE ended (Python's documentation of the
    signal module, "Note on SIGPIPE"). The caller exits with it, without a traceback."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):   # stdout without a file descriptor: nothing more to do
        pass
    return EXIT_OUTPUT_CLOSED
