"""Seed 001 (PD online ILC, SPD ILC): Table 2 (take-off, five gain sets, max |e| per axis at
k = 1, 3, 5, 9), Figure 5's K_on = 0.5 / 1.5, SPD ILC against PD online ILC on the X-Y-Z
translation (Figures 16-17), Table 3 (LQR, max |e_z| on the take-off), and the other missions of
sec. 5 (X-Y short and long, 3-D line, the R = 20 m circle) with eq. 28's Gauss-Markov wind and
eq. 29's D.

001 numbers its iterations from 1: its k = 1 is our k = 0 (columns say 001's k). Setting:
seed001 airframe (Table 1), quintic references of eq. 27 (mavcore/model/trajectories/quintic.py),
torque mode at 100 Hz, the plant's sim reset before each iteration (the take-off starts on the
ground). Disturbances: eq. 29 puts up to 31 N m on roll and pitch, 55x the airframe's 0.565 N m
and, at the take-off's thrust, beyond any rotor speed (rotors would have to push downwards):
rows flown in the paper's scenario (seed001_wind) fail at once, on the real airframe; every other
row flies seed001_wind_feasible (eq. 28's wind and eq. 29's D as printed on z and yaw, D scaled
to 46 % of the authority on roll and pitch).

Gains. 001's z and angle gains act on sums of squared rotor speeds (its eq. 11 drops b), so
they cannot be used in SI (docs/controllers/pd_ilc.md): every Table 2 row is flown twice, with
the gains as printed (K_p = the row, K_d = 1.5 K_p, read in SI) and converted (our SI set,
pd_ilc's defaults, with each channel scaled by the row's ratio to row 1: Table 2's changes,
x10 down on x-y, on the angles, on yaw, kept as changes)."""
from __future__ import annotations

import dataclasses
import math

from gcs_cli.reproduce.baselines import baselines
from gcs_cli.reproduce.core import Column, Row, Table
from offboard.controllers.pd_ilc import TABLE2

AF, WIND, FEASIBLE = "seed001", "seed001_wind", "seed001_wind_feasible"
SI_KP = (0.1, 0.1, 4.0, 60.0, 60.0, 10.0)     # pd_ilc defaults (docs/controllers/pd_ilc.md)
SI_KD = (0.15, 0.15, 4.0, 16.0, 16.0, 5.0)
K001 = (1, 3, 5, 9)                            # 001's iteration numbers (ours: k - 1)
# 001 Table 2: e_x (m), e_z (m), phi (deg), psi (deg) at k = 1, 3, 5, 9, per gain set
T2 = {
    "row1": ((0.5423, 0.05857, 0.01532, 0.005261), (0.02228, 1.157e-5, 1.151e-5, 1.141e-5),
             (1.244, 0.4632, 0.3287, 0.2415), (6.8584, 4.7586, 3.0638, 1.3656)),
    "row2": ((7.472, 2.627, 1.204, 0.5748), (0.02229, 2.099e-5, 1.693e-5, 1.244e-5),
             (2.331, 2.101, 1.298, 1.727), (6.8584, 4.7586, 3.0638, 1.3656)),
    "row3": ((0.5429, 0.05951, 0.01569, 0.005281), (0.2214, 2.414e-4, 3.032e-5, 1.784e-5),
             (1.243, 0.4638, 0.3307, 0.2442), (6.8584, 4.7586, 3.0638, 1.3656)),
    "row4": ((5.132, 0.5954, 0.1487, 0.05173), (0.02231, 1.224e-4, 2.560e-5, 1.298e-5),
             (12.96, 5.599, 3.962, 2.955), (6.8584, 4.7586, 3.0638, 1.3656)),
    "row5": ((0.5421, 0.0594, 0.01577, 0.00536), (0.02213, 1.085e-5, 1.062e-5, 1.062e-5),
             (1.247, 0.4627, 0.3272, 0.2421), (7.9413, 7.6792, 7.4223, 6.9237)),
}
T2_MEASURES = (("e_x", "EX", ".4f"), ("e_z", "EZ", ".4f"), ("phi", "PHI", ".2f"),
               ("psi", "PSI", ".2f"))
T2_COLUMNS = tuple(Column(f"{n} k={k}", m, k - 1, f) for n, m, f in T2_MEASURES for k in K001)


def _t2_paper(row: str) -> dict:
    return {f"{n} k={k}": T2[row][i][j] for i, (n, _, _) in enumerate(T2_MEASURES)
            for j, k in enumerate(K001)}


def _converted(row: str) -> tuple[tuple, tuple]:
    ratio = [a / b for a, b in zip(TABLE2[row], TABLE2["row1"])]
    return (tuple(round(k * r, 6) for k, r in zip(SI_KP, ratio)),
            tuple(round(k * r, 6) for k, r in zip(SI_KD, ratio)))


_TAKEOFF = dict(traj="quintic", traj_set={"segment": "takeoff"}, airframe=AF, scenario=FEASIBLE,
                iterations=9, quick_iterations=2)
SETTING_T = ("take-off 10 m in 5 s (eq. 30), seed001, seed001_wind_feasible (eq. 28 wind, eq. 29 "
             "D with roll / pitch scaled into the actuators), torque mode 100 Hz")


def _table2() -> tuple[Row, ...]:
    out = []
    for n, row in enumerate(TABLE2, 1):
        kp = TABLE2[row]
        out.append(Row(id=f"001-t2-{row}-printed", label=f"pd_ilc, set {n} as printed "
                       f"{list(kp)}", controller="pd_ilc",
                       gains={"kp": kp, "kd": tuple(1.5 * k for k in kp)}, paper=_t2_paper(row),
                       setting=SETTING_T, deviation="001's z / angle gains read in SI (they "
                       "are on squared rotor speeds in 001); roll / pitch D scaled", **_TAKEOFF))
        kp_c, kd_c = _converted(row)
        out.append(Row(id=f"001-t2-{row}-si", label=f"pd_ilc, set {n} converted {list(kp_c)}",
                       controller="pd_ilc", gains={"kp": kp_c, "kd": kd_c},
                       paper=_t2_paper(row), setting=SETTING_T,
                       deviation="SI gains (pd_ilc defaults x the row's ratios to row 1); Q "
                       "filter 0.4 Hz; roll / pitch D scaled", **_TAKEOFF))
    if True:   # the paper's own disturbance: impossible on the airframe (see the module doc)
        out.append(Row(id="001-t2-row1-paperwind", label="pd_ilc, set 1 converted, 001's own "
                       "eq. 29 D (31 N m on roll / pitch)", controller="pd_ilc",
                       paper=_t2_paper("row1"), setting="take-off, seed001, seed001_wind (AS IN "
                       "THE PAPER)", deviation="none: d_phi, d_theta are 55x the authority and "
                       "need reversed rotor thrust, so the vehicle cannot take off",
                       **{**_TAKEOFF, "scenario": WIND, "quick_iterations": 1}))
    base = out[1]
    return tuple(out) + baselines("001-t2", base, SETTING_T)


FIG5_COLUMNS = tuple(Column(f"e_x k={k}", "EX", k - 1, ".4f") for k in K001) + \
    tuple(Column(f"e_z k={k}", "EZ", k - 1, ".4f") for k in K001)


def _fig5() -> tuple[Row, ...]:
    return tuple(dataclasses.replace(_table2()[1], label="pd_ilc, K_on = 1 (set 1 converted)",
                                     paper={"e_x k=9": "monotonic"}) if k == 1.0 else Row(id=f"001-fig5-kon{str(k).replace('.', '')}", label=f"pd_ilc, K_on = {k:g} "
                     "(set 1 converted)", controller="pd_ilc", gains={"k_on": k},
                     paper={"e_x k=9": "monotonic, faster" if k > 1 else
                            ("not monotonic, large" if k < 1 else "monotonic")},
                     setting=SETTING_T, deviation="SI gains; roll / pitch D scaled", **_TAKEOFF)
                 for k in (0.5, 1.0, 1.5))


XYZ_COLUMNS = tuple(Column(f"max k={k}", "EMAX_POS", k - 1, ".3f") for k in K001) + \
    tuple(Column(f"rmse k={k}", "RMSE_POS", k - 1, ".3f") for k in K001)


def _mission(seg: str, law: str, iterations: int, paper: dict) -> Row:
    return Row(id=f"001-{seg.replace('_', '')}-{law.split('_')[0]}", label=f"{law} on {seg}",
               traj="quintic", traj_set={"segment": seg}, controller=law, airframe=AF,
               scenario=FEASIBLE, iterations=iterations,
               quick_iterations=2 if seg == "xy_short" else 1, paper=paper,
               setting=f"001 sec. 5 {seg} (eq. 27), seed001_wind_feasible, torque mode 100 Hz",
               deviation=("flown about 2 m (001: Z = 0, the ground here); " if seg in
                          ("xy_short", "xy_long", "line_3d") else "")
               + "SI gains, Q filter; roll / pitch D scaled")


def _xyz() -> tuple[Row, ...]:
    rows = (_mission("line_3d", "pd_ilc", 9, {"max k=9": "converges (Fig. 16)"}),
            _mission("line_3d", "spd_ilc", 9, {"max k=9": "faster than PD (Fig. 16-17)"}))
    return rows + baselines("001-line3d", rows[0])


MISSION_COLUMNS = tuple(Column(f"max k={k}", "EMAX_POS", k - 1, ".3f") for k in (1, 3, 5)) + \
    tuple(Column(f"rmse k={k}", "RMSE_POS", k - 1, ".3f") for k in (1, 3, 5))
PAPER_MISSION = {"xy_short": ({"max k=5": "PD: ~0 after 9 iterations"},
                              {"max k=5": "< 0.01 m after 6 iterations (Fig. 13)"}),
                 "xy_long": ({}, {"max k=5": "SPD better than PD"}),
                 "circle": ({}, {"max k=5": "SPD better than PD (Fig. 18)"})}


def _missions() -> tuple[Row, ...]:
    out: list[Row] = []
    for seg in ("xy_short", "xy_long", "circle"):
        pd, spd = PAPER_MISSION[seg]
        rows = (_mission(seg, "pd_ilc", 5, pd), _mission(seg, "spd_ilc", 5, spd))
        out += [*rows, *baselines(f"001-{seg.replace('_', '')}", rows[0])]
    return tuple(out)


T3 = {6: 0.0802, 7: 0.0327, 8: 0.0105}


def _lqr_row(q: int, scenario: str, r_exp: float = 8.0, bryson: bool = True) -> Row:
    calm = scenario == "calm"
    r_text = "1e8 Bryson" if bryson else f"{10 ** r_exp:.0e} I SI".replace("e+0", "e")
    suffix = ("-calm" if calm else "") + ("" if bryson else "-si")
    return Row(id=f"001-t3-q{q}{suffix}", label=f"lqr, Q = 1e{q} I, R = {r_text}"
               + (", calm" if calm else ""), controller="lqr",
               gains={"q_exp": float(q), "r_exp": r_exp, "bryson": bryson},
               paper={"max e_z": T3[q]},
               setting=(SETTING_T.replace("seed001_wind_feasible (eq. 28 wind, eq. 29 D with roll "
                                          "/ pitch scaled into the actuators)", "calm (no "
                                          "disturbance, as [4]'s LQR)") if calm else SETTING_T)
               .replace("torque mode 100 Hz", "torque mode 100 Hz, one trial (LQR does not "
                        "learn)"),
               deviation=("R not given in 001: Bryson's rule, 1e8 diag(1 / limit^2) of thrust "
                          "and torques, stable at 100 Hz for all three Q" if bryson else
                          "R = 5e5 I in SI (N, N m), the first choice: the continuous design "
                          "is unstable once sampled at 100 Hz (zero-order-hold spectral radius "
                          "22), the torques chatter at their limits and the vehicle never "
                          "lifts off") + "; linearised hover model of offboard/controllers/"
               "lqr.py" + ("; 001 does not say whether Table 3 flew its disturbances: shown "
                           "in both" if bryson else ""),
               **{**_TAKEOFF, "scenario": scenario, "iterations": 1, "quick_iterations": 1})


def _table3() -> tuple[Row, ...]:
    rows = tuple(_lqr_row(q, FEASIBLE) for q in (6, 7, 8))
    calm = tuple(_lqr_row(q, "calm") for q in (6, 7, 8))
    unstable = (_lqr_row(8, "calm", r_exp=round(math.log10(5e5), 5), bryson=False),)
    ilc = dataclasses.replace(_table2()[1], paper={"max e_z": "1.14e-5 "
                              "(Table 2, k = 9)"}, label="pd_ilc, set 1 converted (k = 9)")
    return rows + calm + unstable + (ilc,) + baselines("001-t3", rows[0])


TABLES = (
    Table("001", "table2", "001 Table 2: take-off, max |e| per axis (m) and max |angle| (deg) "
          "at 001's k = 1, 3, 5, 9", T2_COLUMNS, _table2(),
          note="Cells: ours [001's]. 001 prints e_y = e_x and theta = phi to three digits; "
               "the CSV has e_y, theta and the per-axis RMSE too. Row 3 is printed with five "
               "values; TABLE2 reads the dropped z gain as 50 (001's e_z for it is 10x the "
               "others', which suggests 5)."),
    Table("001", "fig5", "001 Figure 5: K_on = 0.5, 1, 1.5 on the take-off (max |e_x|, |e_z|, m)",
          FIG5_COLUMNS, _fig5(), note="001 prints no numbers for Figure 5, only what it shows."),
    Table("001", "xyz", "001 Figures 16-17: SPD ILC against PD online ILC, X-Y-Z translation "
          "(3-D line to (100, 100, 10) m in 15 s): max |e| and RMSE (m)", XYZ_COLUMNS, _xyz()),
    Table("001", "table3", "001 Table 3: LQR on the take-off, max |e_z| (m)",
          (Column("max e_z", "EZ", None, ".4f"), Column("max |e|", "EMAX_POS", None, ".4f"),
           Column("rmse", "RMSE_POS", None, ".4f")), _table3()),
    Table("001", "missions", "001 sec. 5.2-5.3: X-Y short (10 m / 5 s), X-Y long (100 m / 15 s), "
          "circle (R = 20 m, 20 s): max |e| and RMSE (m) at 001's k = 1, 3, 5", MISSION_COLUMNS,
          _missions(), note="001 shows these as figures, without numbers: its statements are "
                            "in the paper column."),
)
