"""The report of `gcs reproduce`: the tables on the terminal, and a folder with one Markdown page
per paper (the tables, each row's setting, deviation from the paper and its reason, the command
that reruns it), one CSV of every cell, and a PNG per table."""
from __future__ import annotations

import csv
import math
import os
import platform
from pathlib import Path

from gcs_cli.reproduce.core import PAPER_FILES, RowResult, Table

NOT_FLOWN = "not flown (--only)"


def _fmt(v, fmt: str) -> str:
    if isinstance(v, str):
        return v
    return "-" if v is None or not math.isfinite(v) else format(v, fmt)


def cells(table: Table, res: RowResult | None) -> list[str]:
    """One row's cells: 'ours [paper]' (or 'ours' where the paper prints nothing)."""
    if res is None:
        return [NOT_FLOWN] + [""] * (len(table.columns) - 1)
    out = []
    for i, col in enumerate(table.columns):
        ours = _fmt(res.value(col), col.fmt)
        if res.failed and not res.iterations:
            ours = ("FAILED: " + res.failed) if i == 0 else "-"
        p = res.row.paper.get(col.name)
        if p is None:
            out.append(ours)
        else:
            out.append(f"{ours} [{p if isinstance(p, str) else format(p, 'g')}]")
    return out


def ranking(table: Table, results: dict) -> str:
    """'best: A (x), then B (y, 1.8x), ...' by the table's rank column (lowest first)."""
    if not table.rank:
        return ""
    col = next(c for c in table.columns if c.name == table.rank)
    vals = sorted((r.value(col), r.row.label) for r in (results.get(row.id) for row in table.rows)
                  if r is not None and math.isfinite(r.value(col)))
    if not vals:
        return ""
    best = vals[0][0]
    parts = [f"{lab} {v:{col.fmt}}" + (f" ({v / best:.2f}x)" if i and best > 0 else "")
             for i, (v, lab) in enumerate(vals)]
    return f"Ranked by {col.name} (lowest first): " + "; ".join(parts) + "."


def _computed(table: Table) -> tuple[list[str], list[list[str]]]:
    """A computed table's head and rows (computed once per table and run)."""
    if table.key not in _COMPUTED:
        _COMPUTED[table.key] = table.computed()
    return _COMPUTED[table.key]


_COMPUTED: dict[str, tuple[list[str], list[list[str]]]] = {}


def text_table(table: Table, results: dict) -> str:
    head = ["row"] + [c.name for c in table.columns]
    rows = [[row.label] + cells(table, results.get(row.id)) for row in table.rows]
    if table.computed is not None:
        head, rows = _computed(table)
    widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
    widths = [min(w, 60) for w in widths]
    fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
    lines = [table.title, fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*r) for r in rows]
    rank = ranking(table, results)
    return "\n".join(lines + ([rank] if rank else []))


def _md_escape(s: str) -> str:
    return s.replace("|", "\\|")


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        cpu = names[0] if names else cpu
    except OSError:
        pass
    n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{cpu}, {n} CPU(s) available, {platform.system()} {platform.release()}, " \
           f"Python {platform.python_version()}"


def page(paper: str, doc: str, tables: list[Table], results: dict, store: str, header: str,
         png_dir: str = "png") -> str:
    out = [f"# Seed {paper} reproduced over the link (`gcs reproduce {paper}`)", "", header, "",
           f"Source: `{PAPER_FILES[paper]}`. " + " ".join(doc.split("\n\n")[0].split()), ""]
    for para in doc.split("\n\n")[1:]:
        out += [" ".join(para.split()), ""]
    out += ["Cells: ours [the paper's], '-' where a row has no such iteration or measure "
            "(--quick flies fewer iterations).", ""]
    for table in tables:
        out += [f"## {table.title}", ""]
        if table.note:
            out += [table.note, ""]
        if table.computed is not None:
            head, rows = _computed(table)
            out.append("| " + " | ".join(_md_escape(h) for h in head) + " |")
            out.append("|---" * len(head) + "|")
            out += ["| " + " | ".join(_md_escape(c) for c in r) + " |" for r in rows]
            out.append("")
            continue
        out.append("| row | " + " | ".join(_md_escape(c.name) for c in table.columns) + " |")
        out.append("|---" * (len(table.columns) + 1) + "|")
        for row in table.rows:
            out.append(f"| {_md_escape(row.label)} | "
                       + " | ".join(_md_escape(c) for c in cells(table, results.get(row.id)))
                       + " |")
        rank = ranking(table, results)
        if rank:
            out += ["", rank]
        if table.plot != "none":
            out += ["", f"![{table.key}]({png_dir}/{paper}-{table.key}.png)"]
        if table.plot_estimate:
            out += ["", f"![{table.key} estimate]({png_dir}/{paper}-{table.key}-estimate.png)"]
        out += ["", "Rows (setting; deviation from the paper and why; the command that reruns "
                "the row alone):", ""]
        for row in table.rows:
            r = results.get(row.id)
            status = ""
            if r is not None and r.failed:
                status = f" **{'Pending' if row.pending else 'Failed'}**: {r.failed}."
            cmd = "" if row.pending else f" `{(r.row if r else row).command(f'{store}/{row.id}')}`"
            out.append(f"- `{row.id}`: {row.setting or '-'}; {row.deviation or 'as the paper'}."
                       f"{status}{cmd}")
        out.append("")
    return "\n".join(out)


def write_csv(path: Path, tables: list[Table], results: dict, store: str) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["paper", "table", "row", "label", "column", "measure", "k", "ours", "paper_value",
                    "status", "command"])
        for table in tables:
            if table.computed is not None:   # computed cells: row = the first cell, as text
                head, rows = _computed(table)
                for cells_ in rows:
                    for name, v in zip(head[1:], cells_[1:]):
                        w.writerow([table.paper, table.key, cells_[0], cells_[0], name, name, "",
                                    v, "", "computed", ""])
                continue
            for row in table.rows:
                r = results.get(row.id)
                cmd = "" if row.pending or r is None else r.row.command(f"{store}/{row.id}")
                status = "not flown" if r is None else (r.failed or "done")
                for col in table.columns:
                    v = r.value(col) if r is not None else math.nan
                    w.writerow([table.paper, table.key, row.id, row.label, col.name, col.measure,
                                "" if col.k is None else col.k,
                                "" if not math.isfinite(v) else repr(round(v, 9)),
                                row.paper.get(col.name, ""), status, cmd])
                if r is not None:   # every measure of every iteration, not only the columns
                    for k, m in enumerate(r.iterations):
                        for name, v in sorted(m.items()):
                            if isinstance(v, float) and math.isfinite(v):
                                w.writerow([table.paper, table.key, row.id, row.label, "",
                                            name, k, repr(round(v, 9)), "", status, ""])


def plot(path: Path, table: Table, results: dict) -> Path | None:
    from matplotlib.figure import Figure
    flown = [results[r.id] for r in table.rows if r.id in results and results[r.id].traces]
    if table.plot == "none" or not flown:
        return None
    learning = [r for r in flown if len(r.iterations) > 1]
    fig = Figure(figsize=(9.0, 7.0 if learning else 4.2), dpi=100, layout="constrained")
    ax = fig.add_subplot(2 if learning else 1, 1, 1)
    for r in flown:
        tr = r.traces
        if table.plot == "attitude" and "att_ref" in tr:
            axis = ("roll", "pitch", "yaw").index(r.row.traj_set.get("axis", "roll"))
            ax.plot(tr["att_t_s"], [a[axis] for a in tr["att_rad"]], lw=1, label=r.row.id)
        elif "t_s" in tr:
            ax.plot(tr["t_s"], tr["err_m"], lw=1, label=r.row.id)
    if table.plot == "attitude":
        ax.set_ylabel("angle of the stepped axis (rad)")
    else:
        ax.set_ylabel("|position error| (m), last iteration")
        ax.set_yscale("log")
    ax.set_xlabel("time since the reference's start (s, sim)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    ax.set_title(table.title, fontsize=8)
    if learning:
        ax2 = fig.add_subplot(2, 1, 2)
        measure = table.columns[0].measure
        for r in learning:
            ys = [m.get(measure, math.nan) for m in r.iterations]
            ax2.plot(range(len(ys)), ys, "o-", ms=3, lw=1, label=r.row.id)
        ax2.set_xlabel("iteration k (ours, from 0)")
        ax2.set_ylabel(measure)
        ax2.set_yscale("log")
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize=6, ncol=2)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def plot_estimate(path: Path, table: Table, results: dict) -> Path | None:
    """The rows' streamed disturbance estimate d_hat (roll, N m) against the true torque."""
    from matplotlib.figure import Figure
    flown = [results[r.id] for r in table.rows
             if r.id in results and results[r.id].traces.get("dhat_t_s")]
    fig = Figure(figsize=(9.0, 4.2), dpi=100, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    truth_drawn = False
    for r in flown:
        tr = r.traces
        ax.plot(tr["dhat_t_s"], [d[0] for d in tr["dhat_nm"]], lw=1,
                label=f"{r.row.id}: d_hat roll (DEST_RMS {r.value_of('DEST_RMS'):.3f} N m)")
        if "dtrue_nm" in tr and not truth_drawn:
            ax.plot(tr["dhat_t_s"], [d[0] for d in tr["dtrue_nm"]], "k--", lw=1.2,
                    label="true roll torque (scenario)")
            truth_drawn = True
    if not flown:
        ax.text(0.5, 0.5, "no row with a streamed estimate was flown", ha="center",
                transform=ax.transAxes)
    ax.set_xlabel("time since the reference's start (s, sim)")
    ax.set_ylabel("roll disturbance torque (N m, FRD)")
    ax.grid(True, alpha=0.3)
    if flown:
        ax.legend(fontsize=7)
    ax.set_title(table.title + ": the particle filter's estimate", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def structure(md: str) -> list[str]:
    """What must not rot in a committed page: its headings, table heads and row labels."""
    out = []
    for line in md.splitlines():
        if line.startswith("#"):
            out.append(line)
        elif line.startswith("| "):
            out.append(line.split(" | ")[0] + (" | " + " | ".join(line.split(" | ")[1:])
                                                 if line.startswith("| row |") else ""))
        elif line.startswith("- `"):
            out.append(line.split(":")[0])
    return out
