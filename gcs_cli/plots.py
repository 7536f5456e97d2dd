"""Plots of ILC campaigns from the trial store and the iterations' tlogs (matplotlib, Agg).

- the 3-D path of each iteration against the reference (one PNG per iteration);
- the position error against time, every iteration of a campaign in one figure;
- the RMSE against the iteration number (log scale), beside a paper's values when given (seed
  000, sec. 5, Table 4: position RMSE ~0.25 / ~0.08 / ~0.02 m and attitude RMSE ~0.15 / ~0.05 /
  ~0.01 rad at k = 0 / 3 / 7).

Time base: the vehicle's path is LOCAL_POSITION_NED from the iteration's tlog (world NED, m); its
``time_boot_ms`` is the plant's simulated time, so the reference time of a sample is
``t_s = time_boot_ms / 1000 - sim_start_s`` (sim_start_s: when the iteration's reference t = 0
was flown, recorded by the campaign runner). The error is |p_NED - p_ref_NED(t_s)| over the
reference's span [0, duration_s], the RUN phase of docs/protocol.md. The reference comes from
the campaign's trajectory spec (mavcore.model.trajectories.from_spec). The 3-D axes show east, north
and up (= -down) so that the picture is right-handed and the ground is at the bottom.

Figures are built on ``matplotlib.figure.Figure`` (no pyplot global state), saved as PNG.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, NamedTuple, Sequence

import numpy as np

from gcs_cli.args import FilesError, writing
from gcs_cli.connection import GcsError
from gcs_cli.store import CampaignRecord, IterationRecord, Store
from gcs_cli.tlog import read_tlog

DPI = 110


class PaperValues(NamedTuple):
    """Published values to mark beside measured ones: metric name -> {k: value}."""

    label: str
    values: Mapping[str, Mapping[int, float]]


PAPERS: dict[str, PaperValues] = {
    "000": PaperValues("paper: seed 000 Table 4", {"RMSE_POS": {0: 0.25, 3: 0.08, 7: 0.02},
                                            "RMSE_ATT": {0: 0.15, 3: 0.05, 7: 0.01}}),
}

_METRIC_AXES = {"RMSE_POS": "position RMSE (m)", "RMSE_ATT": "attitude RMSE (rad)"}


class IterationTrack(NamedTuple):
    """One iteration's flown path against its reference over [0, duration_s]."""

    k: int
    t_s: np.ndarray           # (n,) reference time, s
    pos_ned_m: np.ndarray     # (n, 3) vehicle, world NED
    ref_ned_m: np.ndarray     # (n, 3) reference at t_s, world NED
    err_m: np.ndarray         # (n,) |pos - ref|


def _reference(campaign: CampaignRecord):
    from mavcore.model.trajectories import TrajectoryError, from_spec
    try:
        return from_spec(campaign.trajectory_spec)
    except TrajectoryError as exc:
        raise GcsError(f"campaign {campaign.id}: its trajectory spec cannot be rebuilt ({exc}); "
                       "the store was written by another version of the trajectory library")


def iteration_track(campaign: CampaignRecord, it: IterationRecord, traj=None,
                    messages=None) -> IterationTrack:
    """Read the iteration's tlog and pair each LOCAL_POSITION_NED with the reference
    (messages: the tlog's messages already read, for a caller that reads it once)."""
    if it.tlog_path is None:
        raise GcsError(f"campaign {campaign.id} iteration k={it.k} has no tlog recorded "
                       f"(status {it.status}); only done iterations can be plotted")
    if it.sim_start_s is None:
        raise GcsError(f"campaign {campaign.id} iteration k={it.k}: the simulated time of its "
                       "reference start was not recorded (the offboard sends it as T_RUN0), so "
                       "its path cannot be put against the reference; re-fly with an offboard "
                       "that reports it, or plot the RMSE with `gcs trial compare`")
    traj = traj if traj is not None else _reference(campaign)
    start = it.sim_start_s
    rows = []
    if messages is None:
        messages = read_tlog(it.tlog_path, "LOCAL_POSITION_NED")
    for rec in messages:
        m = rec.msg
        if m.get_type() != "LOCAL_POSITION_NED":
            continue
        t = m.time_boot_ms / 1000.0 - start
        if -1e-9 <= t <= traj.duration_s + 1e-9:
            rows.append((t, m.x, m.y, m.z, *traj.sample(t).pos_ned_m))
    if not rows:
        raise GcsError(f"tlog {it.tlog_path} has no LOCAL_POSITION_NED within the iteration's "
                       f"reference (t = 0..{traj.duration_s:g} s after sim {start:g} s): was it "
                       "recorded during the run? Re-fly the iteration to plot it")
    a = np.array(sorted(rows))
    return IterationTrack(it.k, a[:, 0], a[:, 1:4], a[:, 4:7],
                          np.linalg.norm(a[:, 1:4] - a[:, 4:7], axis=1))


def _figure(w_in: float, h_in: float):
    from matplotlib.figure import Figure
    return Figure(figsize=(w_in, h_in), dpi=DPI, layout="constrained")


def _title(c: CampaignRecord) -> str:
    return (f"campaign #{c.id} {c.name!r}: {c.trajectory_kind}, {c.controller}, "
            f"scenario {c.scenario}, airframe {c.airframe}")


def _colours(n: int):
    from matplotlib import colormaps
    cmap = colormaps["viridis"]
    return [cmap(i / max(n - 1, 1) * 0.9) for i in range(n)]


def plot_path3d(campaign: CampaignRecord, track: IterationTrack, rmse_m: float | None,
                out_path: Path) -> Path:
    """3-D path of one iteration (solid) against the reference (dashed): east, north, up."""
    from matplotlib.figure import Figure   # no constrained layout: it clips 3-D axis labels
    fig = Figure(figsize=(7.5, 6.5), dpi=DPI)
    fig.subplots_adjust(left=0.0, right=0.95, bottom=0.02, top=0.92)
    ax = fig.add_subplot(projection="3d")
    ref_t = np.linspace(0.0, float(track.t_s[-1]), 400)
    traj = _reference(campaign)
    ref = np.array([traj.sample(t).pos_ned_m for t in ref_t])
    ax.plot(ref[:, 1], ref[:, 0], -ref[:, 2], "k--", lw=1.2, label="reference")
    p = track.pos_ned_m
    ax.plot(p[:, 1], p[:, 0], -p[:, 2], color="tab:blue", lw=1.6, label=f"flown, k={track.k}")
    ax.scatter([p[0, 1]], [p[0, 0]], [-p[0, 2]], color="tab:green", s=30, label="start (t=0)")
    span = np.maximum(np.ptp(np.vstack([ref, p]), axis=0), 0.1)
    # True scale, except that a flat path gets a third of the horizontal size in height
    # (labelled), or a 1 m climb over a 6 m figure-eight reads as a line.
    up_box = max(span[2], max(span[0], span[1]) / 3.0)
    ax.set_box_aspect((span[1], span[0], up_box), zoom=0.92)
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_zlabel("up (m)" + (", scale x%.1f" % (up_box / span[2]) if up_box > span[2] else ""))
    rmse = f", position RMSE {rmse_m:.3g} m" if rmse_m is not None and math.isfinite(rmse_m) else ""
    ax.set_title(f"{_title(campaign)}\niteration k={track.k}{rmse}", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    fig.savefig(out_path)
    return out_path


def plot_error(campaign: CampaignRecord, tracks: Sequence[IterationTrack], out_path: Path) -> Path:
    """Position error |p - p_ref| (m) against reference time (s), one line per iteration."""
    fig = _figure(8.0, 4.5)
    ax = fig.add_subplot()
    for tr, colour in zip(tracks, _colours(len(tracks))):
        ax.plot(tr.t_s, tr.err_m, color=colour, lw=1.2, label=f"k={tr.k}")
    ax.set_xlabel("time since the reference start t (s)")
    ax.set_ylabel("position error |p - p_ref| (m)")
    ax.set_title(f"{_title(campaign)}\nposition error per iteration", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=8, ncol=max(1, math.ceil(len(tracks) / 16)), loc="upper left",
              bbox_to_anchor=(1.01, 1.0), title="iteration")
    fig.savefig(out_path)
    return out_path


def _metric_series(iterations: Sequence[IterationRecord], name: str):
    pts = [(it.k, it.metrics[name]) for it in iterations if it.status == "done"
           and name in it.metrics and math.isfinite(it.metrics[name]) and it.metrics[name] > 0]
    return [k for k, _ in pts], [v for _, v in pts]


def _paper_markers(ax, paper: PaperValues | None, name: str) -> None:
    if paper is None or name not in paper.values:
        return
    ks, vs = zip(*sorted(paper.values[name].items()))
    ax.plot(ks, vs, "r*", ms=12, ls="none", label=paper.label)


def plot_rmse(campaign: CampaignRecord, iterations: Sequence[IterationRecord], out_path: Path,
              paper: PaperValues | None = None) -> Path:
    """RMSE against iteration k (log scale): position and, when recorded, attitude."""
    names = [n for n in _METRIC_AXES if _metric_series(iterations, n)[0]]
    if not names:
        raise GcsError(f"campaign {campaign.id} has no done iteration with RMSE_POS or RMSE_ATT "
                       "to plot: `gcs trial show` lists its iterations and their status")
    fig = _figure(5.0 * len(names), 4.2)
    for i, name in enumerate(names):
        ax = fig.add_subplot(1, len(names), i + 1)
        ks, vs = _metric_series(iterations, name)
        ax.semilogy(ks, vs, "o-", color="tab:blue", label=f"measured ({campaign.controller})")
        _paper_markers(ax, paper, name)
        ax.set_xlabel("iteration k")
        ax.set_ylabel(_METRIC_AXES[name])
        ax.grid(True, which="both", alpha=0.3)
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.legend(fontsize=8)
    fig.suptitle(f"{_title(campaign)}\nRMSE against iteration", fontsize=9)
    fig.savefig(out_path)
    return out_path


def _resolve_paper(paper: PaperValues | str | None) -> PaperValues | None:
    if paper is None or isinstance(paper, PaperValues):
        return paper
    if paper not in PAPERS:
        raise GcsError(f"no paper values {paper!r}; known: {', '.join(PAPERS)}")
    return PAPERS[paper]


def plot_campaign(store: Store, campaign_id: int, out_dir: str | Path | None = None,
                  paper: PaperValues | str | None = None, skip_missing: bool = False
                  ) -> list[Path]:
    """Write path3d_k<k>.png per done iteration, error.png and rmse.png into out_dir (default
    the store's plots/<campaign_id>/); returns the paths. A done iteration whose tlog is missing
    raises GcsError unless skip_missing (then it is left out of the path and error plots)."""
    campaign = store.campaign(campaign_id)
    iterations = store.iterations(campaign_id)
    done = [it for it in iterations if it.status == "done"]
    if not done:
        raise GcsError(f"campaign {campaign_id} has no done iteration to plot (statuses: "
                       f"{', '.join(it.status for it in iterations) or 'none'}); fly one with "
                       "`gcs trial run`")
    missing = [it for it in done if it.tlog_path is None or not it.tlog_path.is_file()]
    if missing and not skip_missing:
        raise FilesError(f"campaign {campaign_id}: tlog missing for k="
                         f"{', '.join(str(it.k) for it in missing)} ({missing[0].tlog_path}); "
                         "restore the files or pass --skip-missing")
    traj = _reference(campaign)
    present = [it for it in done if it.k not in {m.k for m in missing}]
    tracks = [iteration_track(campaign, it, traj) for it in present]
    with writing(out_dir or "the plot directory"):
        out = Path(out_dir) if out_dir is not None else store.plot_dir(campaign_id)
        out.mkdir(parents=True, exist_ok=True)
        paths = [plot_path3d(campaign, tr, it.metrics.get("RMSE_POS"),
                             out / f"path3d_k{tr.k}.png") for tr, it in zip(tracks, present)]
        if tracks:
            paths.append(plot_error(campaign, tracks, out / "error.png"))
        paths.append(plot_rmse(campaign, iterations, out / "rmse.png", _resolve_paper(paper)))
    return paths


def plot_compare(store: Store, ids: Sequence[int], out_path: str | Path,
                 metric: str = "RMSE_POS", paper: PaperValues | str | None = None) -> Path:
    """metric against iteration k (log scale) for several campaigns in one figure."""
    out_path = Path(out_path)
    with writing(out_path):
        out_path.parent.mkdir(parents=True, exist_ok=True)
    fig = _figure(7.5, 4.8)
    ax = fig.add_subplot()
    plotted = 0
    for cid, colour in zip(ids, _colours(len(ids)) if len(ids) > 2 else ("tab:blue", "tab:orange")):
        c = store.campaign(cid)
        ks, vs = _metric_series(store.iterations(cid), metric)
        if ks:
            ax.semilogy(ks, vs, "o-", color=colour,
                        label=f"#{c.id} {c.name}: {c.controller}, {c.scenario}")
            plotted += 1
    if not plotted:
        raise GcsError(f"none of campaigns {', '.join(map(str, ids))} has a done iteration with "
                       f"{metric}; `gcs trial list` shows what each holds")
    _paper_markers(ax, _resolve_paper(paper), metric)
    ax.set_xlabel("iteration k")
    ax.set_ylabel(_METRIC_AXES.get(metric, metric))
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title(f"{metric} against iteration: campaigns {', '.join(f'#{i}' for i in ids)}",
                 fontsize=9)
    ax.legend(fontsize=8)
    with writing(out_path):
        fig.savefig(out_path)
    return out_path
