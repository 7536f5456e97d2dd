"""Plots of a study (matplotlib Figure, Agg, PNG; as gcs_cli/plots.py):

- heatmap.png: for a grid of two dimensions with more than one value each, the metric of each
  point's last iteration (the median over the other dimensions and the draws);
- distribution.png: for random draws, the metric's distribution per law (box plot with the
  points on it), or per value of the first grid dimension when the law is not varied;
- band.png: the metric against the iteration, median and 5-95 % band across points, per law.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from gcs_cli.args import writing
from gcs_cli.plots import DPI


def _figure(w: float = 7.0, h: float = 4.5):
    from matplotlib.figure import Figure
    return Figure(figsize=(w, h), dpi=DPI)


def _last(point, metric: str) -> float:
    its = [it for it in point.iterations if it["status"] == "done"]
    return its[-1]["metrics"].get(metric, math.nan) if its else math.nan


def _label(v) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def _save(fig, path: Path) -> Path:
    with writing(path):
        fig.savefig(path)
    return path


def plot_sweep(store, sid: str, out_dir: str | Path | None, metric: str = "RMSE_POS"
               ) -> list[Path]:
    from gcs_cli import sweep_store
    rec = sweep_store.sweep(store, sid)
    points = [p for p in sweep_store.points(store, sid) if p.status == "done"]
    if not points:
        return []
    d = Path(out_dir) if out_dir else store.root / "plots" / f"sweep-{sid}"
    with writing(d):
        d.mkdir(parents=True, exist_ok=True)
    grid = rec.study.get("grid", {})
    varied = [k for k, v in grid.items() if len(v) > 1]
    law_dim = "controller" if "controller" in varied else (varied[0] if varied else None)
    paths = []
    if len(varied) == 2:
        paths.append(_heatmap(points, varied, metric, d / "heatmap.png", sid))
    if rec.study.get("random"):
        paths.append(_distribution(points, law_dim, metric, d / "distribution.png", sid))
    paths.append(_band(points, law_dim if law_dim == "controller" else None, metric,
                       d / "band.png", sid))
    return paths


def _heatmap(points, dims, metric, path, sid):
    a, b = dims
    xs = sorted({p.params[a] for p in points}, key=str if isinstance(points[0].params[a], str)
                else float)
    ys = sorted({p.params[b] for p in points}, key=str if isinstance(points[0].params[b], str)
                else float)
    z = np.full((len(ys), len(xs)), np.nan)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            vals = [_last(p, metric) for p in points if p.params[a] == x and p.params[b] == y]
            vals = [v for v in vals if math.isfinite(v)]
            if vals:
                z[j, i] = float(np.median(vals))
    fig = _figure()
    ax = fig.add_subplot()
    im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(xs)), [_label(x) for x in xs])
    ax.set_yticks(range(len(ys)), [_label(y) for y in ys])
    for j in range(len(ys)):
        for i in range(len(xs)):
            if math.isfinite(z[j, i]):
                ax.text(i, j, f"{z[j, i]:.3g}", ha="center", va="center", color="w", fontsize=8)
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    fig.colorbar(im, ax=ax, label=f"{metric}, last iteration")
    ax.set_title(f"study {sid}: {metric} (grey: failed)")
    fig.tight_layout()
    return _save(fig, path)


def _groups(points, dim):
    if dim is None:
        return {"all points": points}
    out: dict = {}
    for p in points:
        out.setdefault(p.params.get(dim), []).append(p)
    return out


def _distribution(points, dim, metric, path, sid):
    groups = _groups(points, dim)
    names = list(groups)
    data = [[v for v in (_last(p, metric) for p in groups[n]) if math.isfinite(v)]
            for n in names]
    fig = _figure(max(5.0, 1.6 * len(names) + 2), 4.5)
    ax = fig.add_subplot()
    ax.boxplot([d or [math.nan] for d in data], whis=(5, 95), showfliers=False)
    for i, vals in enumerate(data, 1):
        jitter = np.linspace(-0.15, 0.15, len(vals)) if len(vals) > 1 else [0.0]
        ax.plot(i + np.asarray(jitter), vals, ".", alpha=0.5, color="C1")
    ax.set_xticks(range(1, len(names) + 1), [f"{_label(n)}\n(n={len(d)})"
                                             for n, d in zip(names, data)])
    ax.set_ylabel(f"{metric}, last iteration")
    ax.set_title(f"study {sid}: {metric} over the draws (box: quartiles, whiskers 5-95 %)")
    fig.tight_layout()
    return _save(fig, path)


def _band(points, dim, metric, path, sid):
    fig = _figure()
    ax = fig.add_subplot()
    for n, (name, group) in enumerate(_groups(points, dim).items()):
        ks = sorted({it["k"] for p in group for it in p.iterations})
        med, lo, hi = [], [], []
        for k in ks:
            vals = [it["metrics"].get(metric, math.nan) for p in group for it in p.iterations
                    if it["k"] == k and it["status"] == "done"]
            vals = [v for v in vals if math.isfinite(v)]
            med.append(np.median(vals) if vals else math.nan)
            lo.append(np.percentile(vals, 5) if vals else math.nan)
            hi.append(np.percentile(vals, 95) if vals else math.nan)
        color = f"C{n % 10}"
        ax.plot(ks, med, "o-", color=color, label=f"{_label(name)} median (n={len(group)})")
        ax.fill_between(ks, lo, hi, color=color, alpha=0.2)
    ax.set_xlabel("iteration k")
    ax.set_ylabel(metric)
    if all(v > 0 for line in ax.get_lines() for v in line.get_ydata() if math.isfinite(v)):
        ax.set_yscale("log")
    ax.set_title(f"study {sid}: {metric} per iteration, median and 5-95 % band")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
