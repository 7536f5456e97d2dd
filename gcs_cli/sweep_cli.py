"""`gcs sweep`: run a study file (or a grid given by flags) on Dask, and show, list, export and
plot studies from the trial store (docs/sweeps.md)."""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

from gcs_cli.args import UsageError, parse_pairs, writing
from gcs_cli.connection import GcsError

ACTIONS = ("run", "show", "list", "export", "plot")


def _number(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _grid_values(name: str, text: str):
    """--grid DIM=a,b,c (numbers or names) or DIM=start:stop:num (both ends included)."""
    if text.count(":") == 2 and "," not in text:
        a, b, n = text.split(":")
        try:
            return {"start": float(a), "stop": float(b), "num": int(n)}
        except ValueError:
            raise UsageError(f"--grid {name}={text}: start:stop:num takes two numbers and an "
                             "integer, e.g. --grid gain.AILC_MU=10:100:4") from None
    return [_number(v.strip()) for v in text.split(",") if v.strip()]


def _study_from_flags(args):
    from gcs_cli import sweep_file
    if not args.traj or not args.controller:
        raise UsageError("give a study file (gcs sweep FILE.toml) or at least --traj and "
                         "--controller (and --grid DIM=VALUES) for a grid from flags")
    base = {"traj": args.traj, "controller": args.controller, "iterations": args.iterations,
            "reset": "sim", "rate_hz": args.rate_hz}
    for k in ("scenario", "airframe", "seed"):
        if getattr(args, k) is not None:
            base[k] = getattr(args, k)
    for k, v in parse_pairs(args.set, "--set").items():
        base[f"set.{k}"] = _number(v)
    for k, v in parse_pairs(args.gain, "--gain", example="SMC_LAM_POS=3").items():
        value = _number(v)
        if isinstance(value, str):
            raise UsageError(f"--gain {k}={v}: {v!r} is not a number, e.g. --gain {k}=3")
        base[f"gain.{k.upper()}"] = value
    grid = {k: _grid_values(k, v) for k, v in
            parse_pairs(args.grid, "--grid", example="gain.AILC_MU=10,50,100").items()}
    if not grid:
        raise UsageError("no --grid DIM=VALUES: a flag study varies at least one dimension, "
                         "e.g. --grid gain.AILC_MU=10,50,100 (a study file has more: "
                         "docs/sweeps.md)")
    sid = sweep_file.check_id(args.id, "--id") if args.id else \
        "grid-" + "-".join(k.split(".")[-1] for k in grid)
    return sweep_file.from_dict({"study": {"id": sid}, "base": base, "grid": grid},
                                "flags", sid)


def cmd_sweep_run(args) -> int:
    from gcs_cli import sweep, sweep_file
    from gcs_cli.args import EXIT_REFUSED
    from gcs_cli.store import Store
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers {args.workers}: at least 1")
    if args.workers is not None and args.scheduler:
        raise UsageError("--workers and --scheduler: the cluster's workers are its own; give "
                         "one of the two")
    if args.scheduler and not args.scheduler.startswith(("tcp://", "tls://", "ws://",
                                                         "wss://", "inproc://")):
        raise UsageError(f"--scheduler {args.scheduler}: expected an address such as "
                         "tcp://HOST:8786 (what `dask scheduler` prints)")
    if args.file is not None:
        if any((args.traj, args.controller, args.grid)):
            raise UsageError("a study file and --traj/--controller/--grid: give one of the two")
        study = sweep_file.load(args.file)
        if args.samples is not None:   # a smaller (or larger) Monte Carlo of the same file
            if not study.random or args.samples < 1:
                raise UsageError(f"--samples {args.samples}: for a study with [random] "
                                 "dimensions, at least 1")
            head = {"id": f"{study.id}-n{args.samples}", "description": study.description,
                    "seed": study.seed, "samples": args.samples, "tlogs": study.tlogs,
                    "metric": study.metric}
            study = sweep_file.from_dict({"study": head, "base": study.base,
                                          "grid": study.grid, "random": study.random},
                                         str(args.file))
        if args.id:
            study.id = sweep_file.check_id(args.id, "--id")
    else:
        study = _study_from_flags(args)
    store = Store.open(args.store)
    outcome = sweep.run(study, store, args.workers, args.scheduler, args.retry_failed)
    print(f"study {study.id}: {outcome.done} done, {outcome.failed} failed, "
          f"{outcome.skipped} already stored; {outcome.wall_s:.1f} s wall (store {store.root})")
    if outcome.flown or outcome.skipped:
        print()
        print(show_table(store, study.id, study.metric, top=args.top))
    if not args.no_plots:
        from gcs_cli.sweep_plots import plot_sweep
        paths = plot_sweep(store, study.id, args.plots, study.metric)
        if paths:
            print(f"\nplots: {paths[0].parent}  ({len(paths)} PNG files)")
    failed = sum(p.status == "failed" for p in _points(store, study.id))
    if failed:
        print(f"gcs sweep: {failed} of {outcome.total} points failed; `gcs sweep show "
              f"{study.id}` lists them with their reasons (--retry-failed flies them again)",
              file=sys.stderr)
        return EXIT_REFUSED
    return 0


def _points(store, sid):
    from gcs_cli import sweep_store
    return sweep_store.points(store, sid)


def _value_at(point, metric: str, k: str | int) -> float:
    its = [it for it in point.iterations if it["status"] == "done"]
    if not its:
        return math.nan
    if k == "last":
        it = its[-1]
    elif k == "best":
        return min((it["metrics"].get(metric, math.nan) for it in its), default=math.nan)
    else:
        match = [it for it in its if it["k"] == int(k)]
        if not match:
            return math.nan
        it = match[0]
    return it["metrics"].get(metric, math.nan)


def _check_metric(points, metric: str) -> None:
    names = sorted({n for p in points for it in p.iterations for n in it["metrics"]})
    if names and metric not in names:
        from mavcore.model.trajectories.fields import did_you_mean
        raise UsageError(f"--metric {metric}: not a metric of this study"
                         f"{did_you_mean(metric, names)}; known: {', '.join(names)}")


def show_table(store, sid: str, metric: str = "RMSE_POS", k: str = "last",
               top: int | None = None, descending: bool = False) -> str:
    from gcs_cli import sweep_store
    rec = sweep_store.sweep(store, sid)
    points = sweep_store.points(store, sid)
    _check_metric(points, metric)
    dims = list(points[0].params) if points else []
    scored = [(p, _value_at(p, metric, k)) for p in points]
    scored.sort(key=lambda pv: (not math.isfinite(pv[1]),
                                -pv[1] if descending and math.isfinite(pv[1]) else pv[1],
                                pv[0].idx))
    if top:
        scored = scored[:top]
    head = ["rank", "point", *(d.split(".")[-1] for d in dims), f"{metric} (k={k})", "campaign",
            "status"]
    rows = []
    for rank, (p, v) in enumerate(scored, 1):
        rows.append([str(rank), str(p.idx),
                     *(f"{p.params[d]:.4g}" if isinstance(p.params[d], float) else
                       str(p.params[d]) for d in dims),
                     f"{v:.4f}" if math.isfinite(v) else "-",
                     str(p.campaign_id) if p.campaign_id else "-",
                     p.status + (f": {p.reason[:70]}" if p.reason and p.status != "done" else "")])
    widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head) - 1)]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths) + "  {}"
    counts = {s: sum(p.status == s for p in points) for s in ("done", "failed", "pending",
                                                               "interrupted")}
    title = (f"study {rec.id} ({rec.status}): {len(points)} points, "
             + ", ".join(f"{n} {s}" for s, n in counts.items() if n)
             + (f" - {rec.description}" if rec.description else ""))
    return "\n".join([title, fmt.format(*head), fmt.format(*("-" * w for w in widths), "-" * 6),
                      *(fmt.format(*r) for r in rows)])


def cmd_sweep_show(args) -> int:
    from gcs_cli.store import Store
    store = Store.open(args.store, create=False)
    print(show_table(store, args.id, args.metric, args.iteration, args.top, args.descending))
    return 0


def cmd_sweep_list(args) -> int:
    from gcs_cli import sweep_store
    from gcs_cli.store import Store
    store = Store.open(args.store, create=False)
    rows = sweep_store.sweeps(store)
    if not rows:
        raise GcsError(f"no studies in the store {store.root}: run `gcs sweep FILE.toml` first")
    head = ("id", "created", "status", "points", "done", "failed", "wall s", "description")
    lines = []
    for r in rows:
        pts = sweep_store.points(store, r.id)
        lines.append((r.id, r.created_utc[:19], r.status, str(r.points_planned),
                      str(sum(p.status == "done" for p in pts)),
                      str(sum(p.status == "failed" for p in pts)),
                      f"{r.wall_s:.0f}" if r.wall_s is not None else "-", r.description[:50]))
    widths = [max(len(x[i]) for x in [head] + lines) for i in range(len(head) - 1)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths) + "  {}"
    print("\n".join(fmt.format(*x) for x in [head, *lines]))
    return 0


def cmd_sweep_export(args) -> int:
    from gcs_cli.store import Store
    store = Store.open(args.store, create=False)
    points = _points(store, args.id)
    dims = list(points[0].params) if points else []
    names = sorted({n for p in points for it in p.iterations for n in it["metrics"]})
    header = ["point", *dims, "status", "reason", "campaign", "worker", "k", "k_status", *names]

    def rows():
        for p in points:
            lead = [p.idx, *(p.params[d] for d in dims), p.status, p.reason or "",
                    p.campaign_id or "", p.worker or ""]
            if not p.iterations:
                yield lead + ["", ""] + [""] * len(names)
            for it in p.iterations:
                yield lead + [it["k"], it["status"]] + [
                    "" if not math.isfinite(it["metrics"].get(n, math.nan))
                    else repr(it["metrics"][n]) for n in names]
    if args.out:
        with writing(args.out):
            with open(args.out, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(header)
                w.writerows(rows())
        print(f"wrote {args.out} ({len(points)} points)")
    else:
        w = csv.writer(sys.stdout)
        w.writerow(header)
        w.writerows(rows())
    return 0


def cmd_sweep_plot(args) -> int:
    from gcs_cli import sweep_store
    from gcs_cli.store import Store
    from gcs_cli.sweep_plots import plot_sweep
    store = Store.open(args.store, create=False)
    sweep_store.sweep(store, args.id)
    _check_metric(sweep_store.points(store, args.id), args.metric)
    paths = plot_sweep(store, args.id, args.plots, args.metric)
    if not paths:
        raise GcsError(f"study {args.id}: nothing to plot yet (no point done)")
    for p in paths:
        print(p)
    return 0


def argv_with_action(argv: list[str]) -> list[str]:
    """`gcs sweep FILE.toml` and `gcs sweep --traj ...` mean `gcs sweep run ...`."""
    if len(argv) >= 2 and argv[0] == "sweep" and argv[1] not in ACTIONS and \
            argv[1] not in ("-h", "--help"):
        return [argv[0], "run", *argv[1:]]
    return argv


def add_sweep_command(sub) -> None:
    from gcs_cli.store import add_store_argument
    from offboard.params import KIND_NAMES, LAW_NAMES
    p = sub.add_parser("sweep", help="studies: many campaigns (grids, Monte Carlo) across "
                       "cores and machines on Dask; show, list, export, plot",
                       description="`gcs sweep FILE.toml` runs a study (docs/sweeps.md); "
                       "`gcs sweep show|list|export|plot` read the store.")
    ssub = p.add_subparsers(dest="sweep_command", required=True, metavar="ACTION")
    r = ssub.add_parser("run", help="run a study file, or a grid from flags (the default "
                        "action: `gcs sweep FILE.toml`)")
    r.add_argument("file", nargs="?", type=Path, help="study file (TOML, docs/sweeps.md)")
    r.add_argument("--id", help="the study's id (default: the file's [study] id or its stem); "
                   "rerunning an id flies only its unfinished points")
    r.add_argument("--workers", type=int, metavar="N", help="local Dask workers, one plant + "
                   "offboard pair each (default: this machine's cores)")
    r.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask cluster's "
                   "scheduler instead of a local one")
    r.add_argument("--samples", type=int, metavar="N", help="N random draws instead of the "
                   "file's (a study of its own: the id gets -nN)")
    r.add_argument("--retry-failed", action="store_true", help="fly the failed points again")
    r.add_argument("--top", type=int, default=20, metavar="N", help="rows of the table (20)")
    g = r.add_argument_group("a grid from flags (instead of a file)")
    g.add_argument("--traj", choices=KIND_NAMES)
    g.add_argument("--controller", choices=LAW_NAMES)
    g.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    g.add_argument("--gain", action="append", default=[], metavar="PARAM=VALUE")
    g.add_argument("--grid", action="append", default=[], metavar="DIM=V1,V2,..|A:B:N",
                   help="a varied dimension (controller, airframe, seed, gain.P, set.key, "
                        "mismatch.mass_scale, ...), repeatable: their product is flown")
    g.add_argument("--iterations", type=int, default=1, metavar="N")
    g.add_argument("--scenario", metavar="NAME|FILE")
    g.add_argument("--seed", type=int)
    g.add_argument("--airframe")
    g.add_argument("--rate-hz", type=float, default=100.0)
    add_store_argument(r)
    r.add_argument("--plots", metavar="DIR", help="PNG plots here (default: the store's "
                   "plots/sweep-<id>/)")
    r.add_argument("--no-plots", action="store_true", help="skip the plots")
    r.set_defaults(fn=cmd_sweep_run, command="sweep")

    def metric_options(q):
        q.add_argument("--metric", default="RMSE_POS", help="metric to rank by (RMSE_POS)")
    q = ssub.add_parser("show", help="the points ranked by a metric")
    q.add_argument("id")
    metric_options(q)
    q.add_argument("--iteration", default="last", metavar="K|last|best",
                   help="the iteration whose metric ranks (default: each point's last)")
    q.add_argument("--top", type=int, metavar="N", help="only the N best")
    q.add_argument("--descending", action="store_true", help="highest first")
    add_store_argument(q)
    q.set_defaults(fn=cmd_sweep_show, command="sweep show")
    q = ssub.add_parser("list", help="every study of the store")
    add_store_argument(q)
    q.set_defaults(fn=cmd_sweep_list, command="sweep list")
    q = ssub.add_parser("export", help="CSV: one row per point and iteration")
    q.add_argument("id")
    q.add_argument("--out", metavar="FILE.csv", help="write here (default: stdout)")
    add_store_argument(q)
    q.set_defaults(fn=cmd_sweep_export, command="sweep export")
    q = ssub.add_parser("plot", help="heatmap (2-D grids), distributions per law (Monte "
                        "Carlo), the metric-vs-iteration band")
    q.add_argument("id")
    metric_options(q)
    q.add_argument("--plots", metavar="DIR", help="write here (default: the store's "
                   "plots/sweep-<id>/)")
    add_store_argument(q)
    q.set_defaults(fn=cmd_sweep_plot, command="sweep plot")
