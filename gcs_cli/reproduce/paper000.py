"""Seed 000 (SM-AILC): Table 4, position and attitude RMSE at k = 0, 3, 7, in the paper's setting,
the feasible setting and on the ideal-actuator airframe, attitude and torque mode; the
feasibility table (rotor thrusts needed to fly the lemniscate exactly).

Setting: 000's lemniscate about 2 m (one 10 s period per trial), 8 trials, the plant's sim reset
to the reference's start each trial (the scenario clock restarts, so d(t) repeats). sm_ailc with
SEED000_AILC at 100 Hz (as `gcs demo`), sm_ailc_torque with its defaults at 250 Hz
(docs/controllers/sm_ailc.md)."""
from __future__ import annotations

from gcs_cli.reproduce.baselines import baselines
from gcs_cli.reproduce.core import Column, Row, Table
from offboard.controllers.sm_ailc import SEED000_AILC, TORQUE_RATE_HZ

PAPER = {"pos k=0": 0.25, "pos k=3": 0.08, "pos k=7": 0.02,
         "att k=0": 0.15, "att k=3": 0.05, "att k=7": 0.01}
COLUMNS = tuple([Column(f"pos k={k}", "RMSE_POS", k) for k in (0, 3, 7)]
                + [Column(f"att k={k}", "RMSE_ATT", k) for k in (0, 3, 7)])
SETTINGS = (
    ("paper", "seed000", "seed000_lemniscate",
     "AS IN THE PAPER: d(t) torques 9-18x the airframe's torque authority (real actuators)"),
    ("paper-ideal", "seed000_ideal", "seed000_lemniscate",
     "the paper's d(t) on the IDEAL-ACTUATOR airframe seed000_ideal (NOT a real vehicle: "
     "rotor_max x2.19); d(t) still needs reversed rotor thrust"),
    ("feasible", "seed000", "seed000_lemniscate_feasible",
     "FEASIBLE: d(t) torque channels scaled to ~46 % of the authority (not the paper)"),
    ("feasible-ideal", "seed000_ideal", "seed000_lemniscate_feasible",
     "feasible d(t) on the IDEAL-ACTUATOR airframe seed000_ideal (NOT a real vehicle)"),
)
DEVIATION = {"paper": "d(t) beyond the actuators: the paper assumes unlimited u_phi, u_theta",
             "paper-ideal": "the ideal airframe lifts the rotor-speed limit, not T_i >= 0",
             "feasible": "disturbance scaled into the actuators; lemniscate about 2 m",
             "feasible-ideal": "disturbance scaled; rotor_max x2.19"}


def _rows() -> tuple[Row, ...]:
    out: list[Row] = []
    for key, airframe, scenario, setting in SETTINGS:
        common = dict(traj="lemniscate", airframe=airframe, scenario=scenario, iterations=8,
                      quick_iterations=2, paper=PAPER, setting=setting,
                      deviation=DEVIATION[key])
        att = Row(id=f"000-{key}-att", label="sm_ailc (attitude mode, SEED000_AILC, 100 Hz)",
                  controller="sm_ailc", gains=dict(SEED000_AILC), **common)
        tq = Row(id=f"000-{key}-torque", label="sm_ailc_torque (torque mode, defaults, 250 Hz)",
                 controller="sm_ailc_torque", rate_hz=TORQUE_RATE_HZ, **common)
        out += [att, tq, *baselines(f"000-{key}", att)]
    return tuple(out)


FEASIBILITY_AIRFRAMES = ("seed000", "seed000_ideal")
FEASIBILITY_SCENARIOS = ("calm", "seed000_lemniscate_feasible", "seed000_lemniscate")


def feasibility() -> tuple[list[str], list[list[str]]]:
    """The rotor thrusts that fly Table 4's lemniscate exactly (flat outputs along the
    reference, mavcore.model.feasibility) per airframe and scenario, the scenario's disturbance
    read from its file (truth.py): computed, not flown."""
    from gcs_cli.reproduce.truth import read_scenario
    from mavcore.model.airframe import load_airframe
    from mavcore.model.feasibility import required_rotor_speed_rad_s, rotor_demand
    traj = ROWS[0].spec().trajectory()
    head = ["airframe / scenario", "T_max N", "time > T_max s", "time < 0 s", "infeasible s",
            "peak T_i / T_max", "lowest T_i N", "rotor speed needed rad/s"]
    rows = []
    for name in FEASIBILITY_AIRFRAMES:
        af = load_airframe(name)
        for scenario in FEASIBILITY_SCENARIOS:
            d = rotor_demand(af, traj.sample, read_scenario(scenario), 0.0, traj.duration_s)
            rows.append([f"{name} / {scenario}", f"{d.t_max_n:.2f}", f"{d.time_above_max_s:.2f}",
                         f"{d.time_below_min_s:.2f}", f"{d.time_infeasible_s:.2f}",
                         f"{d.peak_ratio:.2f}", f"{d.min_thrust_n:.2f}",
                         f"{required_rotor_speed_rad_s(d, af.k_thrust_n_s2):.0f} (has "
                         f"{af.rotor_max_rad_s:.0f})"])
    return head, rows


ROWS = _rows()
TABLES = (Table("000", "table4", "000 Table 4: position / attitude RMSE (m / rad) at k = 0, 3, 7",
                COLUMNS, ROWS,
                note="Each row names its setting. 000 Table 4: ~0.25 / 0.08 / 0.02 m and "
                     "~0.15 / 0.05 / 0.01 rad (sec. 5, unlimited actuators). The baselines "
                     "learn nothing: their k = 0 is every k."),
          Table("000", "feasibility", "000: rotor thrusts needed to fly the lemniscate exactly",
                (), (), plot="none", computed=feasibility,
                note="Computed, not flown: flat outputs along Table 4's reference (1 ms grid), "
                     "the scenario's d(t) read from its file; infeasible: some rotor above T_max "
                     "or below 0 (rotors do not reverse). No law can track the reference exactly "
                     "where it is infeasible, whatever its gains or learning: 000's own d(t) "
                     "needs reversed rotor thrust on both airframes."))
