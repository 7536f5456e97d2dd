"""Seed 002 (sliding-mode backstepping, particle filter, fault-tolerant term): Table 4 (settling,
overshoot, IAE of the three laws), the 0.5 N m gust, the 0.2 rad roll-bias fault at t = 10 s with
and without the fault-tolerant term, and the particle filter's estimate against the true
disturbance (the offboard streams d_hat during the run; the truth is the scenario file's).

Setting: seed002 airframe hovering 5 m up, 0.2 rad attitude steps at t = 1 s (002 gives no step
size, mavcore/model/trajectories/attitude.py), laws at 250 Hz in torque mode, metrics of the
stepped axis from the step on, 2 % band (docs/controllers/results-seed002.md). 002's Table 4
takes settling from roll, overshoot from pitch and IAE from yaw: each law flies a step on each
axis, and each row shows all three numbers of its axis, 002's beside the one it prints."""
from __future__ import annotations

from gcs_cli.reproduce.core import Column, Row, Table

LAWS = (("backstepping_002", "standard backstepping", (2.5, 15.0, 0.45)),
        ("smb_002", "sliding-mode backstepping", (1.8, 8.0, 0.30)),
        ("smb_pf_002", "hybrid (SMB + PF + u_R)", (1.2, 3.0, 0.15)),
        ("smb_ft_002", "fault-tolerant hybrid", None))
COLUMNS = (Column("settling s", "SET", None, ".2f"), Column("overshoot %", "OVS", None, ".1f"),
           Column("IAE rad s", "IAE_AX", None, ".3f"), Column("RMS torque N m", "EFFORT", None,
                                                             ".3f"))
PAPER_COLUMN = {"roll": "settling s", "pitch": "overshoot %", "yaw": "IAE rad s"}
SETTING = "seed002, calm, 0.2 rad step at 1 s, 6 s, torque mode 250 Hz"


def _step(law: str, label: str, axis: str, paper, scenario: str = "calm",
          duration: float | None = None, tag: str = "", setting: str = SETTING,
          quick_duration: float | None = None) -> Row:
    col = PAPER_COLUMN[axis]
    value = paper[list(PAPER_COLUMN).index(axis)] if paper else None
    return Row(id=f"002-{tag or 't4'}-{law.replace('_002', '').replace('_', '')}-{axis}",
               label=f"{label} (`{law}`), {axis} step", traj="att_step",
               traj_set={"axis": axis, **({"duration_s": duration} if duration else {})},
               controller=law, airframe="seed002", scenario=scenario, rate_hz=250.0,
               quick_set={"duration_s": quick_duration} if quick_duration else {},
               paper={col: value} if value is not None else {}, setting=setting,
               deviation="step size, band and run length not in 002 (ours: 0.2 rad, 2 %, 6 s);"
                         " the plant's actuators (1.25 / 1.25 / 0.16 N m, 002: +-5 N m)")


def _table4() -> tuple[Row, ...]:
    return tuple(_step(law, label, axis, paper) for law, label, paper in LAWS[:3]
                 for axis in ("roll", "pitch", "yaw"))


DIST_COLUMNS = (Column("IAE roll rad s", "IAE_R", None, ".3f"),
                Column("max roll err rad", "EATT_MAX", None, ".3f"),
                Column("roll err end rad", "EATT_END", None, "+.3f"),
                Column("RMS torque N m", "EFFORT", None, ".3f"),
                Column("PF d_hat RMS err N m", "DEST_RMS", None, ".3f"))


def _gust() -> tuple[Row, ...]:
    return tuple(_step(law, label, "roll", None, "seed002_gust_only", 15.0, "gust",
                       "seed002_gust_only: 0.5 N m roll step from 5 s; roll step, 15 s", 8.0)
                 for law, label, _ in LAWS)


def _fault() -> tuple[Row, ...]:
    return tuple(_step(law, label, "roll", None, "seed002_fault", 15.0, "fault",
                       "seed002_fault: 0.2 rad roll sensor bias from 10 s, calm; roll step, 15 s",
                       12.0)
                 for law, label, _ in (LAWS[2], LAWS[3]))


TABLES = (
    Table("002", "table4", "002 Table 4: settling time, overshoot, IAE of the stepped axis",
          COLUMNS, _table4(), plot="attitude",
          note="002's value is beside the one its Table 4 prints for that axis (settling: "
               "roll, overshoot: pitch, IAE: yaw)."),
    Table("002", "gust", "002: 0.5 N m roll gust from t = 5 s (roll step)", DIST_COLUMNS, _gust(),
          plot="attitude", plot_estimate=True,
          note="002 shows the gust's rejection in a figure, without numbers. Angles as the "
          "vehicle reports them (ATTITUDE). PF d_hat RMS err: the particle filter's torque "
          "estimate d_hat (as the offboard streams it during the run, NAMED_VALUE_FLOAT "
          "DHAT_X/Y/Z at 20 Hz, docs/protocol.md) against the scenario's true torque "
          "(0 before 5 s, 0.5 N m on roll after), RMS over the run of |d_hat - d|; the "
          "laws without the filter have none ('-')."),
    Table("002", "fault", "002: 0.2 rad roll bias fault at t = 10 s, without (smb_pf_002) and "
          "with (smb_ft_002) the fault-tolerant term", DIST_COLUMNS, _fault(), plot="attitude",
          plot_estimate=True,
          note="Angles as the vehicle reports them (ATTITUDE: its estimate, which carries the "
               "bias). The fault is a sensor bias, not a torque: the true external torque is "
               "0, so the particle filter's d_hat error is what it makes of the bias."),
)
