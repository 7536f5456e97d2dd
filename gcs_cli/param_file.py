"""`gcs param save|load FILE`: the vehicle's parameters in QGroundControl's ``.params`` format
(tab-separated ``vehicle-id component-id name value type``, type 6 INT32 / 9 REAL32, as QGC's
ParameterManager::writeParametersToStream writes it) or MAVProxy's ``.parm`` (``NAME VALUE``
per line, as its `param save`), chosen by the file's extension on save and by its content on
load. Loading checks every entry first against the vehicle's parameter metadata (read over
MAVLink FTP: PX4's ``/etc/extras/parameters.json.xz``): an unknown name, a value of the wrong
type or out of range refuses the whole file, naming each bad entry; otherwise the diff is
printed and only the changed values are set."""
from __future__ import annotations

import json
import lzma
import math
from pathlib import Path

from gcs_cli.args import FilesError, UsageError
from gcs_cli.connection import PLANT_COMPID, Vehicle
from gcs_cli.param import INT32, REAL32, list_all, set_

METADATA_PATH = "/etc/extras/parameters.json.xz"


def save(vehicle: Vehicle, path: Path) -> int:
    values = list_all(vehicle, PLANT_COMPID)
    if path.suffix == ".parm":
        text = "".join(f"{n:<16} {v}\n" for n, v in values.items())
    else:
        lines = [f"# Onboard parameters for Vehicle {vehicle.sysid}", "#",
                 "# Stack: PX4 Pro", "# Vehicle: Multi-Rotor", "#",
                 "# Vehicle-Id Component-Id Name Value Type"]
        for n, v in values.items():
            kind = INT32 if isinstance(v, int) else REAL32
            lines.append(f"{vehicle.sysid}\t{PLANT_COMPID}\t{n}\t"
                         f"{v if kind == INT32 else format(v, '.18g')}\t{kind}")
        text = "\n".join(lines) + "\n"
    try:
        path.write_text(text)
    except OSError as exc:
        raise FilesError(f"cannot write {path}: {exc.strerror}; fix: check the path and its "
                         "permissions") from None
    return len(values)


def parse(path: Path) -> list[tuple[int, str, str]]:
    """[(line number, name, value text)] of a .params or .parm file."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise FilesError(f"cannot read {path}: {getattr(exc, 'strerror', None) or exc}; fix: "
                         "check the path") from None
    out = []
    for i, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = line.split("\t") if "\t" in line else line.replace(",", " ").split()
        if len(fields) == 5:            # QGC: sysid compid name value type
            out.append((i, fields[2].strip(), fields[3].strip()))
        elif len(fields) == 2:          # MAVProxy: name value
            out.append((i, fields[0].strip(), fields[1].strip()))
        else:
            raise UsageError(f"{path}:{i}: {raw!r} is neither 'NAME VALUE' (.parm) nor "
                             "'SYSID COMPID NAME VALUE TYPE' (.params); fix: correct the line")
    return out


def metadata(vehicle: Vehicle) -> dict[str, dict]:
    from gcs_cli.ftp_client import read_file
    data = json.loads(lzma.decompress(read_file(vehicle, METADATA_PATH)))
    return {p["name"]: p for p in data["parameters"]}


def check(entries, meta: dict[str, dict], path: Path) -> list[tuple[str, float]]:
    """[(name, value)] of the file, or UsageError naming every bad entry."""
    from mavcore.model.trajectories.fields import did_you_mean
    bad, good = [], []
    for line, name, text in entries:
        m = meta.get(name)
        if m is None:
            bad.append(f"line {line}: {name}: no such parameter{did_you_mean(name, list(meta))}")
            continue
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value) or (m["type"] == "Int32" and not value.is_integer()):
            bad.append(f"line {line}: {name} = {text!r}: not "
                       f"{'an integer' if m['type'] == 'Int32' else 'a number'}")
            continue
        if not m["min"] <= value <= m["max"]:
            bad.append(f"line {line}: {name} = {text}: out of range [{m['min']:g}, "
                       f"{m['max']:g}]")
            continue
        good.append((name, int(value) if m["type"] == "Int32" else value))
    if bad:
        raise UsageError(f"{path}: {len(bad)} bad entr{'y' if len(bad) == 1 else 'ies'}, "
                         "nothing loaded:\n  " + "\n  ".join(bad)
                         + "\nfix: correct or remove these lines")
    return good


def load(vehicle: Vehicle, path: Path, dry_run: bool = False) -> list[tuple[str, float, float]]:
    """Check the whole file, print the diff, set what changed; the diff [(name, old, new)]."""
    entries = parse(path)
    wanted = check(entries, metadata(vehicle), path)
    current = list_all(vehicle, PLANT_COMPID)
    diff = [(n, current[n], v) for n, v in wanted
            if not (current[n] == v or (isinstance(v, float) and
                                        abs(current[n] - v) <= 1e-6 * max(1.0, abs(v))))]
    for name, old, new in diff:
        print(f"{name:<16} {old} -> {new}")
    if not diff:
        print(f"{path}: every value is already set")
    if not dry_run:
        for name, _old, new in diff:
            set_(vehicle, name, new, PLANT_COMPID)
    return diff
