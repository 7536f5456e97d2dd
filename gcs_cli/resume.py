"""`gcs trial resume ID`: continue a stored campaign from its last finished iteration
(docs/reliability.md, "Crash recovery").

A campaign stops part-way when a process it flies with dies (the iteration is stored as
``aborted``: gcs_cli/crash.py), when the GCS itself is killed (the store marks it
``interrupted`` on its next open), on Ctrl-C, or when an iteration fails. Its iterations
k = 0 .. j-1 are done and committed; resume flies k = j .. N-1 on the same campaign id, with
everything the campaign was run from (its stored configuration), and gives the learner back
its memory as it was after k = j-1:

- ``--spawn`` (the default for a campaign that was spawned): the GCS stored the memory after
  every finished iteration (``learners/<id>/iter_<k>.json``, the offboard's own file copied by
  the GCS, the one writer of the store), and starts the new offboard with a copy of the one of
  k = j-1 as its ``--memory`` file, which the offboard loads into the learner of the law the
  GCS then chooses (offboard/node.py). Lockstep being deterministic, the resumed campaign's metrics
  equal an uninterrupted one's (tests/test_gcs_resume.py).
- ``--connect URL`` (a user's own pair): the GCS holds no memory of an offboard it did not
  start (it cannot read one over MAVLink); the offboard keeps its own in its ``--memory``
  file, saved after each iteration it finished. Restart the dead process (the offboard with the
  same ``--memory FILE``) and resume; the running plant must fly the campaign's airframe,
  scenario and seed (else exit 2, nothing moves).
"""
from __future__ import annotations

import dataclasses
import re
import time
from dataclasses import dataclass
from pathlib import Path

from gcs_cli.args import FilesError, UsageError
from gcs_cli.connection import DEFAULT_URL, GcsError


@dataclass(frozen=True)
class ResumePoint:
    campaign_id: int
    k: int                    # the first iteration to fly
    memory: Path | None       # the learner memory after k - 1 (None: none to hand over)


def spec_of(record):
    """The CampaignSpec a stored campaign was run from (its configuration; the controller,
    length, airframe, scenario and seed of its row; a field the configuration of an older
    store lacks: its default)."""
    from gcs_cli.campaign import UNKNOWN, CampaignSpec
    cfg = record.config
    known = {f.name for f in dataclasses.fields(CampaignSpec)}
    spec = CampaignSpec(**{k: v for k, v in cfg.items() if k in known})
    flew = {"airframe": record.airframe, "scenario": record.scenario, "seed": record.seed}
    return dataclasses.replace(spec, controller=record.controller,
                               iterations=record.iterations_planned,
                               **{k: (None if v == UNKNOWN else v) for k, v in flew.items()})


def plan(store, campaign_id: int, spawn: bool):
    """(spec, ResumePoint) for the campaign, or the refusal: UnknownCampaignError (exit 2),
    UsageError for a finished campaign or one whose memory the store does not hold (exit 2),
    GcsError for one a live process flies (exit 1), FilesError for a missing memory file."""
    from offboard.controllers import law_named
    record = store.campaign(campaign_id)
    if record.status == "running":   # Store.open has marked those of ended processes
        raise GcsError(f"campaign {campaign_id} is being flown by process {record.pid} on "
                       f"{record.host}: wait for it, or stop it (Ctrl-C) first")
    done = {it.k: it for it in store.iterations(campaign_id) if it.status == "done"}
    k = 0
    while k in done:
        k += 1
    if k >= record.iterations_planned:
        raise UsageError(f"campaign {campaign_id} is finished: all its "
                         f"{record.iterations_planned} iterations are done, nothing to resume "
                         f"(`gcs trial show {campaign_id}`); `gcs trial run` flies a new one")
    spec = spec_of(record)
    try:
        spec.validate()
    except GcsError as exc:
        raise UsageError(f"campaign {campaign_id} cannot be flown by this gcs: {exc}") from None
    memory = None
    if k > 0 and law_named(spec.controller).learning and spawn:
        memory = done[k - 1].learner_path
        if memory is None:
            raise UsageError(f"campaign {campaign_id} was flown with --connect: the store holds "
                             f"no learner memory of it (its offboard keeps its own --memory "
                             f"file); resume it with --connect on that pair")
        if not memory.is_file():
            raise FilesError(f"the learner memory after k = {k - 1} of campaign {campaign_id} "
                             f"is missing ({memory}); fix: restore the store's learners/ "
                             "directory, or fly the campaign again with `gcs trial run`")
    if spawn and spec.airframe is None:
        raise UsageError(f"campaign {campaign_id} flew a vehicle that does not say what it "
                         "simulates, so it cannot be spawned again; resume it with --connect")
    return spec, ResumePoint(campaign_id, k, memory)


def learned(vehicle) -> int | None:
    """How many iterations the offboard's learner memory holds (its STATUS text's
    ``learned=N``, docs/protocol.md); None when it does not say (a law without a learner, or an
    offboard of another build)."""
    from gcs_cli.connection import OFFBOARD_COMPID, mavlink
    from mavcore.wire import ACT_STATUS, CMD_TRIAL
    if vehicle.command(CMD_TRIAL, ACT_STATUS, compid=OFFBOARD_COMPID) != \
            mavlink.MAV_RESULT_ACCEPTED:
        return None
    texts = [t for c, t in vehicle.command_texts if c == OFFBOARD_COMPID]
    text = texts[-1] if texts else ""   # (it comes after the ack:)
    if "learned=" not in text:
        text = vehicle.recv_text(1.0, lambda m: m.get_srcComponent() == OFFBOARD_COMPID)
    match = re.search(r"\blearned=(\d+)", text)
    return int(match.group(1)) if match else None


def check_memory(vehicle, point: ResumePoint, spawn: bool) -> None:
    """Before anything moves: the offboard's learner must hold the memory after k - 1 (k
    iterations), the one the uninterrupted campaign would fly k with. UsageError (exit 2) with
    the fix otherwise: a user's offboard restarted without its --memory file (0), or one that
    went on to finish an iteration the store did not record (a GCS killed mid-iteration)."""
    n = learned(vehicle)
    if n is None or n == point.k:
        return
    if spawn:   # the store's own snapshot did not load: a bug or a damaged file
        raise GcsError(f"the spawned offboard's learner holds {n} iterations, not the "
                       f"{point.k} of the memory handed to it ({point.memory}); see its log")
    raise UsageError(f"the offboard's learner memory holds {n} iterations; campaign "
                     f"{point.campaign_id} continues at k = {point.k} and needs the memory "
                     f"after k = {point.k - 1} ({point.k} iterations): restart `offboard` with "
                     "the --memory file it had then (it saves the memory there after every "
                     "iteration it finishes), or fly the campaign again")


def cmd_trial_resume(args) -> int:
    from gcs_cli import campaign
    from gcs_cli.campaign_cli import report
    from gcs_cli.store import Store
    if args.spawn and args.connect:
        raise UsageError("--spawn and --connect URL: choose one (--spawn starts a new pair, "
                         "--connect uses a running one)")
    store = Store.open(args.store, create=False)
    record = store.campaign(args.id)
    spawn = args.spawn or (args.connect is None and bool(record.config.get("spawn", True)))
    spec, point = plan(store, args.id, spawn)
    url = None if spawn else (args.connect or DEFAULT_URL)
    handed = f", learner memory after k = {point.k - 1}" if point.memory else ""
    print(f"resuming campaign {args.id} ({record.name}) at k = {point.k} of "
          f"{spec.iterations}{handed}, " + ("spawning plant + offboard" if spawn else
                                             f"on {url}"), flush=True)
    t0 = time.monotonic()
    cid = campaign.run(spec, store, url, spawn, resume=point)
    return report(store, cid, args, t0)


def add_resume_command(trial_sub, output_options) -> None:
    p = trial_sub.add_parser(
        "resume", help="continue a stopped campaign from its last finished iteration",
        description="Continue a campaign that stopped part-way (a process died, the gcs was "
        "killed, Ctrl-C, a failed iteration) from its last finished iteration, on the same "
        "campaign id, with its stored configuration and the learner memory as it was after "
        "that iteration (docs/reliability.md, 'Crash recovery').")
    p.add_argument("id", type=int, metavar="ID", help="campaign id (`gcs trial list`)")
    p.add_argument("--spawn", action="store_true",
                   help="start a new plant + offboard in lockstep, the offboard given the "
                        "stored learner memory (default for a campaign flown with --spawn)")
    p.add_argument("--connect", metavar="URL",
                   help="use a running pair (default for a campaign flown with --connect: "
                        f"{DEFAULT_URL}); its offboard keeps its own learner memory (restart "
                        "it with the same --memory FILE)")
    output_options(p)
    p.set_defaults(fn=cmd_trial_resume, command="trial resume")
