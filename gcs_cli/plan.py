"""`gcs plan`: build a reference trajectory, print its peaks and feasibility, plot or export it.

Offline (no vehicle): the trajectory comes from `mavcore.model.trajectories.make_trajectory` with the
`--set key=value` overrides, the verdict from `summarize(traj, airframe)` (docs/trajectories.md,
"Feasibility": thrust needed = mass * |acc - g|, tilt needed = atan2(|acc_horizontal|,
g - acc_down), both world NED). Exit codes as every gcs command (gcs_cli/args.py): 0 feasible,
1 infeasible or unbounded (the verdict names the quantity and its time), 2 for an unknown kind,
key or airframe or a bad value, 3 when the CSV or PNG cannot be written.
"""
from __future__ import annotations

import argparse
import math
import textwrap
from typing import Sequence

from gcs_cli.args import FilesError, UsageError, check_airframe, parse_pairs
from gcs_cli.connection import GcsError
from mavcore.model.trajectories import (KINDS, TrajectoryError, describe, make_trajectory, samples,
                                   summarize, to_csv)
# The per-sample needs use the summary's own formula, so the plot and the verdict agree.
from mavcore.model.trajectories.summary import _needs

DEFAULT_AIRFRAME = "x500"
TILT_LIMIT_DEG, THRUST_MARGIN = 35.0, 0.9   # summarize's defaults (PX4 MPC_TILTMAX_AIR)


def parse_sets(items: Sequence[str]) -> dict[str, str]:
    """['key=value', ...] -> {key: value}; raises TrajectoryError for an item without '='."""
    return parse_pairs(items, "--set", TrajectoryError, "radius_m=2")


def _default_text(info, resolved) -> str:
    if info.default is None:   # resolved by the kind (quintic: per segment)
        return f"auto ({getattr(resolved, info.name):g} at the defaults)"
    return f"{info.default:g}" if isinstance(info.default, float) else str(info.default)


def kinds_help() -> str:
    """The kinds and, per kind, its parameters with defaults (for --help)."""
    lines = ["trajectory kinds and their parameters (--set NAME=VALUE; docs/trajectories.md):"]
    for kind in KINDS:
        resolved = make_trajectory(kind).params
        lines.append(f"\n  {kind}")
        for info in describe(kind):
            extra = f" (one of: {', '.join(info.choices)})" if info.choices else ""
            lines.append(f"    {info.name:<18} default {_default_text(info, resolved):<9}"
                         f" {info.doc}{extra} [{info.source}]")
    lines.append("\nexit status: 0 feasible, 1 infeasible or unbounded on the airframe, 2 bad "
                 "kind/key/value/airframe, 3 CSV or PNG not written (`gcs --help`)")
    return "\n".join(lines)


def summary_lines(s, airframe: str) -> list[str]:
    """Human-readable peaks of a TrajectorySummary (SI units, times from the reference's t=0);
    a reference with steps (s.jumps_t_s) has its peaks marked unbounded / not computable."""
    n = int(math.floor(s.duration_s / s.dt_s + 1e-9)) + 1
    out = [f"trajectory  {s.kind}: duration {s.duration_s:.2f} s, sampled every {s.dt_s:g} s "
           f"({n} samples)",
           f"start speed {s.start_speed_m_s:7.2f} m/s" + (
               "   (moves at t=0: the offboard flies to the start point first)"
               if s.start_speed_m_s > 1e-6 else "")]
    if s.jumps_t_s:
        at = ", ".join(f"{t:.2f}" for t in s.jumps_t_s)
        out += [f"steps       at t={at} s (the reference jumps there)",
                "peak speed  unbounded          (infinite at each step)",
                "peak accel  unbounded          (infinite at each step)",
                f"peak tilt   not computable     (the step's direction decides it; limit "
                f"{TILT_LIMIT_DEG:g} deg)"]
        if s.peak_thrust_n is not None:
            out.append(f"peak thrust unbounded          (infinite at each step; "
                       f"{s.available_thrust_n:.1f} N on {airframe})")
    else:
        out += [f"peak speed  {s.peak_speed_m_s:7.2f} m/s    at t={s.peak_speed_t_s:.2f} s",
                f"peak accel  {s.peak_acc_m_s2:7.2f} m/s^2  at t={s.peak_acc_t_s:.2f} s",
                f"peak tilt   {math.degrees(s.peak_tilt_rad):7.1f} deg    at "
                f"t={s.peak_tilt_t_s:.2f} s (limit {TILT_LIMIT_DEG:g} deg)"]
        if s.peak_thrust_n is not None:
            out.append(f"peak thrust {s.peak_thrust_n:7.1f} N      at "
                       f"t={s.peak_specific_thrust_t_s:.2f} s "
                       f"({100 * s.peak_thrust_n / s.available_thrust_n:.0f} % of "
                       f"{s.available_thrust_n:.1f} N on {airframe}, limit "
                       f"{100 * THRUST_MARGIN:.0f} %)")
    out.append(f"verdict     {s.verdict}")
    return out


def _label(traj) -> str:
    changed = [f"{i.name}={getattr(traj.params, i.name):g}" if isinstance(
        getattr(traj.params, i.name), float) else f"{i.name}={getattr(traj.params, i.name)}"
        for i in describe(traj.name) if i.default != getattr(traj.params, i.name)
        and i.default is not None]
    return traj.name + (f" ({', '.join(changed)})" if changed else " (defaults)")


def _mark_steps(ax, jumps_t_s) -> None:
    """Vertical lines at the reference's steps, where the derivatives are unbounded."""
    for i, t in enumerate(jumps_t_s):
        ax.axvline(t, color="tab:red", ls=":", lw=1.2,
                   label="step: unbounded" if i == 0 else None)


def plot(traj, summary, airframe, path: str, dt_s: float) -> None:
    """3-D path (east, north, up) and the profiles vs time, written as a PNG (matplotlib Agg)."""
    try:
        import matplotlib
    except ImportError:
        raise GcsError("--plot needs matplotlib: pip install matplotlib") from None
    matplotlib.use("Agg")   # files only: no display needed
    import matplotlib.pyplot as plt

    pts = samples(traj, dt_s)
    t = [p.t_s for p in pts]
    fig = plt.figure(figsize=(16, 9))
    # Fixed spacing: constrained layout does not see a 3-D axis' labels and overlaps them.
    grid = fig.add_gridspec(2, 3, width_ratios=(1.4, 1, 1), left=0.01, right=0.95, top=0.9,
                            bottom=0.07, wspace=0.38, hspace=0.32)
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    north, east = [p.pos_ned_m[0] for p in pts], [p.pos_ned_m[1] for p in pts]
    up = [-p.pos_ned_m[2] for p in pts]
    ax3.plot(east, north, up, lw=1.8, label="path")
    ax3.scatter([east[0]], [north[0]], [up[0]], color="tab:green", s=40, label="start (t=0)")
    ax3.scatter([east[-1]], [north[-1]], [up[-1]], color="tab:red", marker="s", s=40,
                label=f"end (t={t[-1]:.1f} s)")
    ax3.scatter([east[0]], [north[0]], [up[0]], color="tab:green", s=25)   # on top of the end
    spans = [max(v) - min(v) for v in (east, north, up)]
    # True proportions (a circle looks round), but a flat axis keeps a readable height.
    ax3.set_box_aspect([max(s, 0.4 * max(spans), 1e-3) for s in spans], zoom=0.9)
    ax3.set_xlabel("east (m)")
    ax3.set_ylabel("north (m)")
    ax3.set_zlabel("altitude (m, up)", labelpad=8)
    ax3.set_title("path (world NED shown as east/north/up)")
    ax3.legend(loc="upper left", fontsize=8)

    panels = ((grid[0, 1], "position", "pos_ned_m", "m"),
              (grid[0, 2], "velocity", "vel_ned_m_s", "m/s"),
              (grid[1, 1], "acceleration", "acc_ned_m_s2", "m/s²"))
    for cell, title, field, unit in panels:
        ax = fig.add_subplot(cell)
        for i, axis in enumerate(("north", "east", "down")):
            ax.plot(t, [getattr(p, field)[i] for p in pts], label=axis)
        ax.set_title(f"{title} (NED)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{title} ({unit})")
        ax.grid(alpha=0.3)
        if field != "pos_ned_m":
            _mark_steps(ax, summary.jumps_t_s)
        ax.legend(fontsize=8)

    ax = fig.add_subplot(grid[1, 2])
    _mark_steps(ax, summary.jumps_t_s)
    needs = [_needs(p.acc_ned_m_s2) for p in pts]
    ax.plot(t, [math.degrees(n[1]) for n in needs], color="tab:purple", label="tilt needed")
    ax.axhline(TILT_LIMIT_DEG, color="tab:purple", ls="--", lw=1,
               label=f"tilt limit {TILT_LIMIT_DEG:g} deg")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tilt (deg)")
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.plot(t, [airframe.mass_kg * n[0] for n in needs], color="tab:orange",
              label="thrust needed")
    twin.axhline(THRUST_MARGIN * airframe.max_total_thrust_n, color="tab:orange", ls="--", lw=1,
                 label=f"{100 * THRUST_MARGIN:.0f} % of max thrust")
    twin.set_ylabel("thrust (N)")
    # Head room above both curves and limits for the legend.
    ax.set_ylim(0, max(TILT_LIMIT_DEG, max(math.degrees(n[1]) for n in needs)) * 1.45)
    twin.set_ylim(0, 1.45 * max(airframe.max_total_thrust_n,
                                max(airframe.mass_kg * n[0] for n in needs)))
    handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    ax.legend(handles, [h.get_label() for h in handles], fontsize=8, loc="upper center",
              ncol=2)
    ax.set_title(f"tilt and thrust needed on {airframe.name}")

    verdict = "feasible" if summary.feasible else \
        "UNBOUNDED (steps)" if summary.jumps_t_s else "INFEASIBLE"
    fig.suptitle(f"{_label(traj)}: {traj.duration_s:g} s, {verdict} on {airframe.name}",
                 fontsize=13)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def cmd_plan(args) -> int:
    try:
        traj = make_trajectory(args.kind, parse_sets(args.set))
        airframe = check_airframe(args.airframe)
        summary = summarize(traj, airframe, dt_s=args.dt)
    except TrajectoryError as exc:
        raise UsageError(str(exc)) from None
    print("\n".join(summary_lines(summary, airframe.name)))
    try:
        if args.csv:
            rows = to_csv(traj, args.csv, dt_s=args.dt)
            print(f"csv         {args.csv} ({rows} rows)")
        if args.plot:
            plot(traj, summary, airframe, args.plot, args.dt)
            print(f"plot        {args.plot}")
    except OSError as exc:
        raise FilesError(f"cannot write {exc.filename}: {exc.strerror}; fix: check the path") \
            from None
    if not summary.feasible:
        raise GcsError(summary.verdict)   # cli prints it as one line and exits 1
    return 0


def add_plan_command(subparsers, common_parent=None) -> argparse.ArgumentParser:
    """Register `gcs plan` (offline: common_parent's --connect does not apply and is unused)."""
    p = subparsers.add_parser(
        "plan", help="build a reference trajectory, check feasibility, plot or export it",
        description=textwrap.fill(
            "Build a reference trajectory (mavcore.model.trajectories), print its duration and peak "
            "speed, acceleration, tilt and thrust with their times, and whether the airframe "
            "can fly it (thrust within 90 % of its maximum, tilt within 35 deg). Offline: no "
            "vehicle needed.", 79),
        epilog=kinds_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("kind", metavar="KIND", help=f"trajectory kind: {', '.join(KINDS)}")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one parameter of the kind (repeatable; names below)")
    p.add_argument("--airframe", default=DEFAULT_AIRFRAME, metavar="NAME",
                   help=f"airframe for thrust and the verdict: a shipped name (x500, seed000 "
                        f"... seed004) or a .toml path (default {DEFAULT_AIRFRAME})")
    p.add_argument("--plot", metavar="FILE.png",
                   help="write the 3-D path and the position/velocity/acceleration and "
                        "tilt/thrust profiles vs time to this PNG")
    p.add_argument("--csv", metavar="FILE",
                   help="write the samples (t, NED position to snap, yaw and its rates) as CSV")
    p.add_argument("--dt", type=float, default=0.01, metavar="S",
                   help="sampling period of the summary, plot and CSV in seconds (default 0.01)")
    p.set_defaults(fn=cmd_plan)
    return p
