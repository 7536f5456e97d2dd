"""`gcs trial list | show | compare | export`: the read side of the trial store (gcs_cli/store.py).

``add_trial_view_commands(trial_subparsers, common_parent)`` registers the four subcommands on
the ``gcs trial`` subparser (gcs_cli/cli.py wires it beside ``gcs trial run``); each sets
``fn(args) -> int``. Failures a person can fix (no store, no campaign, unknown id, missing
files) raise GcsError with the fix. Tables are aligned plain text, each number column at
fixed decimals: a metric's own (DECIMALS), otherwise enough for four significant digits of the
column's largest value.
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from pathlib import Path
from typing import Sequence

from gcs_cli.args import FilesError
from gcs_cli.connection import GcsError
from gcs_cli.store import CampaignRecord, IterationRecord, Store, add_store_argument

# docs/protocol.md "Results of an iteration", in that order; other names follow sorted
METRIC_ORDER = ("ITER", "RMSE_POS", "RMSE_ATT", "EMAX_POS", "ISE", "IAE", "T_SETTLE", "VIOL",
                "SAT", "DUR", "LRN_DU")


# Fixed decimals of the metrics (their units' useful resolution: mm, mrad, 10 ms, counts).
DECIMALS = {"ITER": 0, "RMSE_POS": 3, "RMSE_ATT": 3, "EMAX_POS": 3, "ISE": 4, "IAE": 3,
            "T_SETTLE": 2, "VIOL": 0, "SAT": 0, "DUR": 2, "LRN_DU": 4}
SIGNIFICANT, MAX_DECIMALS = 4, 6


def column_decimals(values: Sequence[object]) -> int:
    """Decimals that give the largest finite float of a column four significant digits (0-6)."""
    floats = [abs(v) for v in values if isinstance(v, float) and math.isfinite(v)]
    top = max(floats, default=0.0)
    if top == 0.0:
        return 3 if floats else 0
    return max(0, min(MAX_DECIMALS, SIGNIFICANT - 1 - math.floor(math.log10(top))))


def format_table(headers: Sequence[str], rows: Sequence[Sequence[object]],
                 decimals: Sequence[int | None] | None = None) -> str:
    """Columns padded to their widest cell; numbers (and '-') right-aligned, text left. Floats
    of a column share its decimals (decimals[i], None or absent: column_decimals)."""
    given = list(decimals or [])
    places = [given[i] if i < len(given) and given[i] is not None else
              column_decimals([r[i] for r in rows]) for i in range(len(headers))]
    cells = [[str(h) for h in headers]] + [[_cell(v, d) for v, d in zip(r, places)]
                                           for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    numeric = [all(_is_number(r[i]) for r in cells[1:]) for i in range(len(headers))]
    lines = ["  ".join(c.rjust(w) if num else c.ljust(w)
                       for c, w, num in zip(r, widths, numeric)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return text == "-"


def _cell(v: object, decimals: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.{decimals}f}"
    return str(v)


def metric_names(iterations: Sequence[IterationRecord]) -> list[str]:
    names = {n for it in iterations for n in it.metrics}
    return [n for n in METRIC_ORDER if n in names] + sorted(names - set(METRIC_ORDER))


def _open(args) -> Store:
    return Store.open(args.store, create=False)


def _done(iterations: Sequence[IterationRecord]) -> list[IterationRecord]:
    return [it for it in iterations if it.status == "done"]


def _rmse(it: IterationRecord | None) -> float | None:
    return None if it is None else it.metrics.get("RMSE_POS")


# ---- list -------------------------------------------------------------------------------------
def cmd_list(args) -> int:
    with _open(args) as store:
        campaigns = store.campaigns()
        if not campaigns:
            raise GcsError(f"the store {store.root} holds no campaign yet: fly one with "
                           "`gcs trial run`, or point --store at another store")
        rows = []
        for c in campaigns:
            done = _done(store.iterations(c.id))
            rows.append((c.id, c.created_utc[:16].replace("T", " "), c.name, c.status,
                         c.trajectory_kind, c.controller, c.scenario,
                         f"{len(done)}/{c.iterations_planned}",
                         _rmse(done[0] if done else None), _rmse(done[-1] if done else None)))
    rmse = DECIMALS["RMSE_POS"]
    print(format_table(("id", "created (UTC)", "name", "status", "trajectory", "controller",
                        "scenario", "iters", "first RMSE m", "last RMSE m"), rows,
                       [None] * 8 + [rmse, rmse]))
    return 0


# ---- show -------------------------------------------------------------------------------------
def _config_lines(c: CampaignRecord, iterations: Sequence[IterationRecord]) -> list[str]:
    params = json.dumps(c.trajectory_spec.get("params", {}), sort_keys=True)
    pairs = [("status", f"{c.status} (pid {c.pid} on {c.host})"), ("created", c.created_utc),
             ("trajectory", f"{c.trajectory_kind} {params}"), ("controller", c.controller),
             ("gains", json.dumps(c.gains, sort_keys=True)), ("scenario", c.scenario),
             ("seed", c.seed), ("airframe", c.airframe), ("reset mode", c.reset_mode),
             ("iterations", f"{len(_done(iterations))} done of {c.iterations_planned} planned"),
             ("wall time", "-" if c.wall_s is None else f"{c.wall_s:.1f} s"),
             ("sim time", "-" if c.sim_s is None else f"{c.sim_s:.1f} s"),
             ("configuration", json.dumps(c.config, sort_keys=True))]
    if c.note:
        pairs.append(("note", c.note))
    return [f"campaign #{c.id} {c.name!r}"] + [f"  {k:<14}{v}" for k, v in pairs]


def _file_cell(path: Path | None) -> str:
    if path is None:
        return "-"
    return str(path) if path.is_file() else f"{path} (missing)"


def _ulog_cell(it: IterationRecord) -> str:
    """The flight log an iteration was flown in, and where in it (the ULog's timestamps are the
    vehicle's sim time, as sim_start_s .. sim_end_s)."""
    if it.ulog_path is None:
        return "-"
    span = ""
    if it.sim_start_s is not None and it.sim_end_s is not None:
        span = f" (t = {it.sim_start_s:.2f} .. {it.sim_end_s:.2f} s)"
    if isinstance(it.ulog_path, str):    # on the vehicle
        return (f"{it.ulog_path}{span} on the vehicle: `gcs log download` after landing, "
                "`gcs log show FILE.ulg`")
    return _file_cell(it.ulog_path) + span


def cmd_show(args) -> int:
    with _open(args) as store:
        c = store.campaign(args.id)
        iterations = store.iterations(args.id)
        print("\n".join(_config_lines(c, iterations)))
        print()
        if not iterations:
            print("no iterations recorded yet")
        else:
            names = metric_names(iterations)
            rows = [(it.k, it.status, it.sim_start_s, *(it.metrics.get(n) for n in names),
                     it.reason or "") for it in iterations]
            print(format_table(("k", "status", "sim start s", *names, "reason"), rows,
                               [None, None, 2, *(DECIMALS.get(n) for n in names)]))
            print("\nfiles:")
            for it in iterations:
                print(f"  k={it.k}  tlog {_file_cell(it.tlog_path)}")
                print(f"  {' ' * len(str(it.k))}    learner {_file_cell(it.learner_path)}")
                print(f"  {' ' * len(str(it.k))}    ulog {_ulog_cell(it)}")
        if args.plot:
            from gcs_cli.plots import plot_campaign
            paths = plot_campaign(store, args.id, args.out_dir, paper=args.paper,
                                  skip_missing=args.skip_missing)
            print("\nplots:")
            print("\n".join(f"  {p}" for p in paths))
    return 0


# ---- compare ----------------------------------------------------------------------------------
def cmd_compare(args) -> int:
    ids = list(dict.fromkeys(args.ids))   # keep the order given, once each
    with _open(args) as store:
        campaigns = [store.campaign(i) for i in ids]
        per = {c.id: {it.k: it.metrics.get(args.metric) for it in _done(store.iterations(c.id))}
               for c in campaigns}
        ks = sorted({k for m in per.values() for k in m})
        if not ks:
            raise GcsError(f"campaigns {', '.join(map(str, ids))} have no done iteration: "
                           "`gcs trial show ID` tells why")
        print(format_table(["k"] + [f"#{c.id} {c.name}" for c in campaigns],
                           [[k] + [per[c.id].get(k) for c in campaigns] for k in ks],
                           [None] + [DECIMALS.get(args.metric)] * len(campaigns)))
        print(f"({args.metric}; controllers: "
              + ", ".join(f"#{c.id} {c.controller}/{c.scenario}" for c in campaigns) + ")")
        if not args.no_plot:
            from gcs_cli.plots import plot_compare
            out = args.out or store.root / "plots" / f"compare_{'_'.join(map(str, ids))}.png"
            print(f"plot: {plot_compare(store, ids, out, metric=args.metric, paper=args.paper)}")
    return 0


# ---- export -----------------------------------------------------------------------------------
def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None           # JSON has no NaN: null, as the store keeps it
    if isinstance(v, Path):
        return str(v)
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    return v


def export_json(c: CampaignRecord, iterations: Sequence[IterationRecord]) -> str:
    doc = {"campaign": _jsonable(c._asdict()),
           "iterations": [_jsonable(it._asdict()) for it in iterations]}
    return json.dumps(doc, indent=2, sort_keys=False) + "\n"


def export_csv(c: CampaignRecord, iterations: Sequence[IterationRecord]) -> str:
    """One row per iteration, the campaign's configuration repeated in every row (tidy: files
    of several campaigns concatenate)."""
    names = metric_names(iterations)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["campaign_id", "name", "controller", "scenario", "trajectory", "airframe",
                "seed", "reset_mode", "k", "status", "started_utc", "finished_utc",
                "sim_start_s", "sim_end_s", *names, "reason", "tlog_path", "learner_path",
                "trajectory_spec", "gains", "ulog_path"])
    for it in iterations:
        w.writerow([c.id, c.name, c.controller, c.scenario, c.trajectory_kind, c.airframe,
                    c.seed, c.reset_mode, it.k, it.status, it.started_utc, it.finished_utc or "",
                    _num(it.sim_start_s), _num(it.sim_end_s),
                    *(_num(it.metrics.get(n)) for n in names), it.reason or "",
                    it.tlog_path or "", it.learner_path or "",
                    json.dumps(c.trajectory_spec, sort_keys=True),
                    json.dumps(c.gains, sort_keys=True), it.ulog_path or ""])
    return buf.getvalue()


def _num(v: float | None) -> str:
    return "" if v is None else repr(float(v))   # repr: floats read back exactly; nan as 'nan'


def cmd_export(args) -> int:
    fmt = args.format or ("json" if args.out and str(args.out).endswith(".json") else "csv")
    with _open(args) as store:
        c = store.campaign(args.id)
        iterations = store.iterations(args.id)
    text = (export_json if fmt == "json" else export_csv)(c, iterations)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    try:
        Path(args.out).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise FilesError(f"cannot write {args.out}: {exc.strerror}; pick a writable --out FILE") \
            from None
    print(f"wrote {args.out} ({fmt}, {len(iterations)} iterations)")
    return 0


# ---- registration -----------------------------------------------------------------------------
def add_trial_view_commands(trial_subparsers, common_parent: argparse.ArgumentParser | None = None
                            ) -> None:
    """Register list, show, compare and export on the `gcs trial` subparsers. --store is added
    to each unless common_parent already defines it."""
    from gcs_cli.plots import PAPERS
    parents = [common_parent] if common_parent is not None else []

    def add(name: str, text: str, fn):
        p = trial_subparsers.add_parser(name, parents=parents, help=text, description=text)
        try:
            add_store_argument(p)
        except argparse.ArgumentError:
            pass   # the common parent has it
        p.set_defaults(fn=fn, command=f"trial {name}")   # errors read "gcs trial show: ..."
        return p

    def paper_option(p):
        p.add_argument("--paper", choices=sorted(PAPERS),
                       help="mark a paper's values beside the RMSE (000: seed 000 Table 4)")

    add("list", "list the campaigns of the store", cmd_list)
    p = add("show", "a campaign's configuration, per-iteration metrics and files", cmd_show)
    p.add_argument("id", type=int, help="campaign id (gcs trial list)")
    p.add_argument("--plot", action="store_true",
                   help="write the 3-D path, error and RMSE plots (PNG) and print their paths")
    p.add_argument("--out-dir", metavar="DIR", help="plot directory (default "
                   "<store>/plots/<id>/)")
    p.add_argument("--skip-missing", action="store_true",
                   help="plot without iterations whose tlog is missing")
    paper_option(p)
    p = add("compare", "a metric per iteration of several campaigns side by side, and a plot",
            cmd_compare)
    p.add_argument("ids", type=int, nargs="+", metavar="ID", help="campaign ids")
    p.add_argument("--metric", default="RMSE_POS", help="metric to compare (default RMSE_POS)")
    p.add_argument("--out", metavar="FILE", help="plot file (default "
                   "<store>/plots/compare_<ids>.png)")
    p.add_argument("--no-plot", action="store_true", help="print the table only")
    paper_option(p)
    p = add("export", "metrics per iteration and the configuration, as CSV or JSON", cmd_export)
    p.add_argument("id", type=int, help="campaign id (gcs trial list)")
    p.add_argument("--format", choices=("csv", "json"),
                   help="default: json for an --out ending in .json, else csv")
    p.add_argument("--out", metavar="FILE", help="output file (default stdout)")
