"""`gcs compare --test payload-helix`: seed 004's table, ours beside the paper's, and its plots.

004 (004_cf4a66b9fcae3b79.txt, "Simulation" and its comparison table) flies its payload along a
helix with Delta_v on the payload and e_px(0) = 0.25 m, and compares the fixed-time controller
(FTC) with backstepping sliding mode (BSMC): ISE (x 1e-3) and IAE (x 1e-2) per axis, the largest
constraint violation, the settling time "to 2 % of the final bound". Ours are the offboard's
payload metrics of each trial (offboard/metrics.py, PayloadMetrics: PISE_*, PIAE_*, PVIOL,
PSETTLE), the same indices over the same funnel for every law; the paper's x, y, z are our north,
west, up (the helix's frame, mavcore/model/trajectories/helix.py), so |e| per axis is the same.

The plots come from each trial's tlog: the payload's ODOMETRY from component 169 (recorded at 50 Hz
of sim time, gcs_cli/campaign.py), the vehicle's LOCAL_POSITION_NED, the trial's T_RUN0.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

# 004's table: ISE x/y/z (x 1e-3), IAE x/y/z (x 1e-2), max violation (m), settling (s)
PAPER_004 = {
    "ftc": ((12.5, 11.8, 9.6), (5.2, 4.9, 4.1), 0.0, 3.2),
    "bsmc": ((45.7, 48.2, 52.1), (18.9, 20.3, 22.5), 0.08, 7.8),
}


def paper_row(law: str):
    """004's row for one of our laws (ftc_* and bsmc_* laws are 004's two), or None."""
    for key, row in PAPER_004.items():
        if law.startswith(key):
            return row
    return None


def table(results) -> str:
    """One row per law (ours) and under it 004's, in 004's units."""
    head = ["law", "ISE_x", "ISE_y", "ISE_z", "IAE_x", "IAE_y", "IAE_z", "max viol m",
            "settle s"]
    rows = []
    for r in results:
        m = r.metrics
        if r.failed:
            rows.append([r.controller] + ["-"] * (len(head) - 1) + [f"FAILED: {r.failed}"])
            continue
        cells = [r.controller]
        cells += [_cell(m.get(f"PISE_{a}"), 1e3, ".1f") for a in "NED"]
        cells += [_cell(m.get(f"PIAE_{a}"), 1e2, ".1f") for a in "NED"]
        cells += [_cell(m.get("PVIOL"), 1.0, ".3f"), _cell(m.get("PSETTLE"), 1.0, ".2f")]
        rows.append(cells)
        p = paper_row(r.controller)
        if p is not None:
            rows.append(["  004"] + [f"{v:g}" for v in p[0]] + [f"{v:g}" for v in p[1]]
                        + ["none" if p[2] == 0 else f"{p[2]:g}", f"~{p[3]:g}"])
    widths = [max(len(x[i]) for x in [head] + rows) for i in range(len(head))]
    fmt = "  ".join(f"{{:>{w}}}" if i else f"{{:<{w}}}" for i, w in enumerate(widths))
    lines = ["ISE x 1e-3 m^2 s, IAE x 1e-2 m s (004's units); x, y, z = north, west, up",
             fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*r[:len(head)]) + ("  " + r[-1] if len(r) > len(head) else "")
              for r in rows]
    return "\n".join(lines)


def _cell(v, scale: float, fmt: str) -> str:
    return "-" if v is None or not math.isfinite(v) else format(v * scale, fmt)


class PayloadTrack(NamedTuple):
    """One trial's recorded flight on reference time (s): payload and vehicle positions (NED,
    m), swing angles (phi_L, theta_L, rad), the reference (NED, m)."""

    t_s: list
    payload_ned_m: list
    swing_rad: list
    vehicle_t_s: list
    vehicle_ned_m: list


def track(tlog_path, t_run0_s: float, duration_s: float) -> PayloadTrack:
    """The payload (component 169's ODOMETRY) and vehicle (LOCAL_POSITION_NED) of a trial."""
    from gcs_cli.connection import PLANT_COMPID
    from gcs_cli.tlog import read_tlog
    from mavcore.model.rotation import q_to_euler
    from mavcore.wire import PAYLOAD_COMPID
    t, pos, swing, vt, vpos = [], [], [], [], []
    for rec in read_tlog(tlog_path, ["ODOMETRY", "LOCAL_POSITION_NED"]):
        m = rec.msg
        if m.get_type() == "ODOMETRY" and m.get_srcComponent() == PAYLOAD_COMPID:
            tk = m.time_usec * 1e-6 - t_run0_s
            if -1e-9 <= tk <= duration_s + 1e-9:
                t.append(tk)
                pos.append((m.x, m.y, m.z))
                roll, pitch, _ = q_to_euler(tuple(m.q))
                swing.append((roll, pitch))
        elif m.get_type() == "LOCAL_POSITION_NED" and m.get_srcComponent() == PLANT_COMPID:
            tk = m.time_boot_ms * 1e-3 - t_run0_s
            if -1e-9 <= tk <= duration_s + 1e-9:
                vt.append(tk)
                vpos.append((m.x, m.y, m.z))
    return PayloadTrack(t, pos, swing, vt, vpos)


def plot(traj, results, tracks: dict, out_path: Path, title: str, funnel) -> Path:
    """Three panels per figure: the payload error per axis inside +-kappa(t), the swing angles,
    the 3-D paths of vehicle and payload with the reference. One PNG."""
    from matplotlib.figure import Figure
    from offboard.metrics import funnel_bound_m
    fig = Figure(figsize=(11.0, 8.5), dpi=110, layout="constrained")
    grid = fig.add_gridspec(3, 2)
    err_axes = [fig.add_subplot(grid[i, 0]) for i in range(3)]
    swing_ax = fig.add_subplot(grid[0, 1])
    path_ax = fig.add_subplot(grid[1:, 1], projection="3d")
    ts = [i * 0.02 for i in range(int(traj.duration_s * 50) + 1)]
    kap = [funnel_bound_m(t, funnel) for t in ts]
    sign = (1.0, -1.0, -1.0)   # 004's x, y, z: north, west, up
    for i, (ax, name) in enumerate(zip(err_axes, ("e_x north", "e_y west", "e_z up"))):
        ax.fill_between(ts, [-k for k in kap], kap, color="0.85", label="funnel +-kappa(t)")
        for r in results:
            tr = tracks.get(r.controller)
            if tr is None or not tr.t_s:
                continue
            ax.plot(tr.t_s, [sign[i] * (p[i] - traj.sample(t).pos_ned_m[i])
                             for t, p in zip(tr.t_s, tr.payload_ned_m)], label=r.controller)
        ax.set_ylabel(f"{name} (m)")
        ax.grid(True, alpha=0.3)
    err_axes[0].legend(fontsize=7)
    err_axes[0].set_title(title, fontsize=9)
    err_axes[-1].set_xlabel("time since the reference's start (s, sim)")
    for r in results:
        tr = tracks.get(r.controller)
        if tr is None or not tr.t_s:
            continue
        swing_ax.plot(tr.t_s, [math.degrees(s[0]) for s in tr.swing_rad],
                      label=f"{r.controller} phi_L")
        swing_ax.plot(tr.t_s, [math.degrees(s[1]) for s in tr.swing_rad], "--",
                      label=f"{r.controller} theta_L")
        path_ax.plot([p[0] for p in tr.payload_ned_m], [-p[1] for p in tr.payload_ned_m],
                     [-p[2] for p in tr.payload_ned_m], label=f"{r.controller} payload")
        path_ax.plot([p[0] for p in tr.vehicle_ned_m], [-p[1] for p in tr.vehicle_ned_m],
                     [-p[2] for p in tr.vehicle_ned_m], ":", label=f"{r.controller} vehicle")
    ref = [traj.sample(t).pos_ned_m for t in ts]
    path_ax.plot([p[0] for p in ref], [-p[1] for p in ref], [-p[2] for p in ref], "k--",
                 label="reference (payload)")
    path_ax.set_xlabel("north (m)")
    path_ax.set_ylabel("west (m)")
    path_ax.set_zlabel("up (m)")
    path_ax.legend(fontsize=6)
    swing_ax.set_ylabel("swing angle (deg)")
    swing_ax.grid(True, alpha=0.3)
    swing_ax.legend(fontsize=6)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_path)
    return out_path
