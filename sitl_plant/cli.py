"""`sitl-plant`: run the simulated PX4-like quadrotor on PX4 SITL's MAVLink ports."""
from __future__ import annotations

import argparse
import logging
import math
import sys

from mavcore.geo import DEFAULT_HOME
from mavcore.process import endpoint_arg, pin_to_cpu, run_loop, stop_on_signals


def _home(text: str) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"bad home {text!r}: expected LAT,LON,ALT_M "
                                         "e.g. 47.397742,8.545594,489.4") from None
    return lat, lon, alt


def _speed_factor(text: str) -> float:
    """--speed-factor: a number >= 0, or `max` (= 0: lockstep as fast as the peer answers)."""
    if text.strip().lower() == "max":
        return 0.0
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 <= value <= 1000.0:
        raise argparse.ArgumentTypeError(f"bad speed factor {text!r}: a number from 0 to 1000 "
                                         "(1 = real time), or max")
    return value


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="sitl-plant",
        description="Simulated quadrotor that PX4 clients (MAVSDK, MAVProxy, QGroundControl) "
                    "accept as PX4 SITL. GCS link: binds 18570+N, sends to 127.0.0.1:14550. "
                    "API/offboard link: binds 14580+N, sends to 127.0.0.1:14540+N.")
    ap.add_argument("--instance", type=int, default=0, metavar="N",
                    help="instance number: sysid N+1 and PX4's port offsets (default 0)")
    ap.add_argument("--airframe", default="x500", metavar="NAME|FILE",
                    help="airframe name (x500, seed000..seed004) or a TOML file (default x500)")
    ap.add_argument("--scenario", default="calm", metavar="NAME|FILE",
                    help="disturbance/wind scenario name or TOML file (default calm)")
    ap.add_argument("--seed", type=int, default=None,
                    help="random seed for the scenario's random elements (default: the file's)")
    ap.add_argument("--speed-factor", type=_speed_factor, default=1.0, metavar="F|max",
                    help="sim time per wall time, as PX4_SIM_SPEED_FACTOR (default 1), in real "
                         "time and in lockstep; max (or 0): lockstep as fast as the peer answers"
                         " (real time at 1 without one). Parameter SIM_SPEED_FAC changes it at "
                         "run time")
    ap.add_argument("--physics-rate-hz", type=float, default=1000.0, metavar="HZ",
                    help="RK4 physics rate (default 1000)")
    ap.add_argument("--control-rate-hz", type=float, default=250.0, metavar="HZ",
                    help="onboard attitude/rate controller rate (default 250)")
    ap.add_argument("--lockstep-timeout", type=float, default=1.0, metavar="S",
                    help="leave lockstep after S wall seconds without a setpoint (default 1)")
    ap.add_argument("--lockstep", action="store_true",
                    help="start paused at t=0 until an offboard peer enables lockstep (so the run"
                         " is deterministic from boot); real time if none comes in "
                         "--lockstep-wait seconds")
    ap.add_argument("--lockstep-wait", type=float, default=30.0, metavar="S",
                    help="with --lockstep, how long to wait for the peer (default 30)")
    ap.add_argument("--gcs-bind", type=endpoint_arg, metavar="[HOST:]PORT",
                    help="GCS link local port (default 18570+N)")
    ap.add_argument("--gcs-remote", type=endpoint_arg, metavar="[HOST:]PORT",
                    help="GCS link default peer (default 127.0.0.1:14550)")
    ap.add_argument("--api-bind", type=endpoint_arg, metavar="[HOST:]PORT",
                    help="API/offboard link local port (default 14580+N)")
    ap.add_argument("--api-remote", type=endpoint_arg, metavar="[HOST:]PORT",
                    help="API/offboard link default peer (default 127.0.0.1:14540+N)")
    ap.add_argument("--home", type=_home, default=DEFAULT_HOME, metavar="LAT,LON,ALT_M",
                    help="home position (default PX4 SIH's 47.397742,8.545594,489.4)")
    ap.add_argument("--state-log", metavar="FILE",
                    help="write the binary state log (docs/architecture.md) to FILE")
    ap.add_argument("--root", metavar="DIR",
                    help="the vehicle's root directory: flight logs (log/YYYY-MM-DD/HH_MM_SS.ulg,"
                         " one per armed flight) and the files MAVLink FTP serves (default "
                         "~/.local/state/sitl-plant/rootfs/N, $XDG_STATE_HOME if set; "
                         "docs/logs.md)")
    ap.add_argument("--param-pck", action="store_true",
                    help="serve @PARAM/param.pck over MAVLink FTP (the packed parameter table "
                         "MAVProxy and QGroundControl ask for at connect, with its start, count "
                         "and withdefaults options) as PX4 main (PX4-Autopilot#28435) serves "
                         "it; off by default: the plant is v1.16, whose FTP has no such file "
                         "(docs/logs.md)")
    ap.add_argument("--dataman", metavar="FILE",
                    help="keep missions, fences and rally points in FILE across restarts (PX4 "
                         "SITL's dataman file; default: in memory, lost on restart)")
    ap.add_argument("--duration", type=float, metavar="S",
                    help="stop after S seconds of wall time (default: run until signalled)")
    ap.add_argument("--cpu", type=int, metavar="N",
                    help="pin the process to CPU N; pinning the plant and its lockstep peer to the"
                         " same CPU avoids cross-CPU wake-ups (about 1.7x faster lockstep here)")
    ap.add_argument("--signing-key", metavar="FILE",
                    help="MAVLink 2 signing key file (32-byte secret, or PX4's 40 bytes: "
                         "secret and timestamp): every link signs what it sends and refuses "
                         "unsigned control messages (MAV_SIGN_CFG 1); a missing FILE is "
                         "written by the first SETUP_SIGNING (docs/reliability.md, Signing)")
    ap.add_argument("--log-file", metavar="FILE", help="write the plant's log to FILE")
    ap.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        filename=args.log_file,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    from sitl_plant.physics.dynamics import BACKEND
    from sitl_plant.simulator import Plant, PlantConfig

    if args.physics_rate_hz <= 0 or args.control_rate_hz <= 0:
        print("sitl-plant: --physics-rate-hz and --control-rate-hz must be > 0",
              file=sys.stderr)
        return 2
    cfg = PlantConfig(instance=args.instance, airframe=args.airframe, scenario=args.scenario,
                      seed=args.seed, speed_factor=args.speed_factor,
                      physics_rate_hz=args.physics_rate_hz, control_rate_hz=args.control_rate_hz,
                      lockstep_timeout_s=args.lockstep_timeout, gcs_bind=args.gcs_bind,
                      gcs_remote=args.gcs_remote, api_bind=args.api_bind,
                      api_remote=args.api_remote, home=args.home, state_log=args.state_log,
                      duration_s=args.duration, root=args.root,
                      lockstep_wait_s=args.lockstep_wait if args.lockstep else 0.0,
                      dataman=args.dataman, signing_key=args.signing_key,
                      param_pck=args.param_pck)
    if not pin_to_cpu("sitl-plant", args.cpu):
        return 2
    try:
        plant = Plant(cfg)
    except (OSError, ValueError, KeyError) as exc:
        print(f"sitl-plant: {exc}", file=sys.stderr)
        return 2

    stop_on_signals(plant)
    gcs, api = plant.links
    logging.getLogger("sitl_plant").info(
        "start: airframe %s, scenario %s (seed %s), physics %s Hz (%s backend), control %s Hz, "
        "speed factor %s", plant.airframe.name, plant.scenario.name, plant.scenario.seed,
        cfg.physics_rate_hz, BACKEND, cfg.control_rate_hz,
        f"{cfg.speed_factor:g}" if cfg.speed_factor else "max (lockstep unpaced)")
    print(f"sitl-plant ready instance={cfg.instance} gcs_bind={gcs.bind.port} "
          f"gcs_remote={gcs.remote[0]}:{gcs.remote[1]} api_bind={api.bind.port} "
          f"api_remote={api.remote[0]}:{api.remote[1]}", flush=True)
    try:
        run_loop("sitl-plant", plant.run)
    finally:
        plant.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
