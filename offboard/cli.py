"""`offboard`: the companion-computer process (compid 191) that flies the chosen control law."""
from __future__ import annotations

import argparse
import logging
import sys

from mavcore.process import endpoint_arg, output_closed, pin_to_cpu, run_loop, stop_on_signals


def build_parser() -> argparse.ArgumentParser:
    from offboard.params import LAW_NAMES, KIND_NAMES
    ap = argparse.ArgumentParser(
        prog="offboard",
        description="Companion computer (compid 191) on the plant's API link: runs a control "
                    "law every tick and flies trials commanded over MAVLink (docs/protocol.md).",
        epilog="laws: " + ", ".join(LAW_NAMES) + ". trajectories: " + ", ".join(KIND_NAMES)
               + ". Parameters (gains, trajectory): `offboard --list-params`.")
    ap.add_argument("--instance", type=int, default=0, metavar="N",
                    help="plant instance: binds 14540+N and talks to 127.0.0.1:14580+N")
    ap.add_argument("--bind", type=endpoint_arg, metavar="[HOST:]PORT",
                    help="local port the plant's API link sends to (default 14540+N)")
    ap.add_argument("--plant", type=endpoint_arg, metavar="HOST:PORT",
                    help="the plant's API link (default 127.0.0.1:14580+N)")
    ap.add_argument("--controller", choices=LAW_NAMES, help="control law (parameter OFB_CTRL)")
    ap.add_argument("--rate-hz", type=float, help="control rate (parameter OFB_RATE_HZ)")
    ap.add_argument("--traj", choices=KIND_NAMES, help="trajectory kind (parameter TRJ_KIND)")
    ap.add_argument("--set", action="append", default=[], metavar="PARAM=VALUE",
                    help="set any offboard parameter at start, e.g. --set SMC_LAM_POS=3 "
                         "(repeatable)")
    ap.add_argument("--airframe", default="x500",
                    help="the node's model of the vehicle, used to normalise thrust and torque "
                         "(may differ from the plant's: model mismatch)")
    ap.add_argument("--lockstep", action="store_true",
                    help="ask the plant for lockstep at the control period (deterministic; "
                         "as fast as the plant's speed factor allows, SIM_SPEED_FAC)")
    ap.add_argument("--memory", metavar="FILE",
                    help="learner memory (JSON): loaded at start, saved after each iteration")
    ap.add_argument("--telemetry-timeout", type=float, default=0.5, metavar="S",
                    help="stop sending setpoints after S s without ODOMETRY (default 0.5)")
    ap.add_argument("--cpu", type=int, metavar="N", help="pin to CPU N (pin the plant to the "
                    "same CPU for the fastest lockstep)")
    ap.add_argument("--duration", type=float, metavar="S", help="stop after S wall seconds")
    ap.add_argument("--list-params", action="store_true", help="print the parameters and exit")
    ap.add_argument("--signing-key", metavar="FILE",
                    help="MAVLink 2 signing key file (the plant's): sign everything, accept "
                         "only frames signed with it (docs/reliability.md, Signing)")
    ap.add_argument("--log-file", metavar="FILE")
    ap.add_argument("-v", "--verbose", action="store_true")
    return ap


def _overrides(args, ap) -> dict[str, float]:
    from offboard.params import KIND_NAMES, LAW_VALUES, OFFBOARD_PARAMS
    names = {p.name for p in OFFBOARD_PARAMS}
    out: dict[str, float] = {}
    if args.controller:
        out["OFB_CTRL"] = LAW_VALUES[args.controller]
    if args.rate_hz is not None:
        out["OFB_RATE_HZ"] = args.rate_hz
    if args.traj:
        out["TRJ_KIND"] = KIND_NAMES.index(args.traj)
    for item in args.set:
        name, _, value = item.partition("=")
        name = name.strip().upper()
        if name not in names:
            import difflib
            close = difflib.get_close_matches(name, sorted(names), n=1)
            ap.error(f"--set {item}: unknown parameter {name}"
                     + (f" (did you mean {close[0]}?)" if close else "")
                     + "; see --list-params")
        try:
            out[name] = float(value)
        except ValueError:
            ap.error(f"--set {item}: {value!r} is not a number")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    try:   # `offboard --list-params | head` (or --help) closes the pipe early: stop quietly
        args = ap.parse_args(argv)
        if args.list_params:
            from offboard.params import OFFBOARD_PARAMS
            for p in OFFBOARD_PARAMS:
                print(f"{p.name:<16} {p.type:<6} {p.default:<12g} {p.unit:<7} {p.description}")
            sys.stdout.flush()
            return 0
    except BrokenPipeError:
        return output_closed()
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        filename=args.log_file,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    overrides = _overrides(args, ap)
    if not pin_to_cpu("offboard", args.cpu):
        return 2
    from offboard.node import NodeConfig, OffboardNode
    cfg = NodeConfig(instance=args.instance, bind=args.bind, plant=args.plant,
                     airframe=args.airframe, lockstep=args.lockstep, memory=args.memory,
                     telemetry_timeout_s=args.telemetry_timeout, overrides=overrides,
                     duration_s=args.duration, signing_key=args.signing_key)
    try:
        node = OffboardNode(cfg)
    except (OSError, ValueError, TypeError, KeyError) as exc:
        print(f"offboard: {exc}", file=sys.stderr)
        return 2

    stop_on_signals(node)
    print(f"offboard ready law={node.law_name} bind={node.link.bind.port} "
          f"plant={node.link.remote[0]}:{node.link.remote[1]}", flush=True)
    try:
        run_loop("offboard", node.run)
    finally:
        node.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
