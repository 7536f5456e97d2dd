"""Airframe files (mavcore/model/airframes/*.toml) and their validation (physics/airframe.py)."""
from __future__ import annotations

import dataclasses
import tomllib

import pytest

from mavcore.model.airframe import (AIRFRAME_DIR, Airframe, AirframeError,
                                         airframe_from_mapping, list_airframes, load_airframe)

EXPECTED = ("seed000", "seed000_ideal", "seed001", "seed002", "seed003", "seed004", "x500")
PHYSICAL_KEYS = ("geometry", "mass_kg", "inertia_kg_m2", "arm_length_m", "k_thrust_n_s2",
                 "k_torque_nm_s2", "rotor_inertia_kg_m2", "motor_tau_s", "rotor_min_rad_s",
                 "rotor_max_rad_s", "drag_lin_n_s_m", "drag_rot_nm_s_rad")


def _raw(name: str) -> dict:
    with open(AIRFRAME_DIR / f"{name}.toml", "rb") as f:
        return tomllib.load(f)


def test_every_seed_and_x500_is_shipped():
    assert list_airframes() == EXPECTED


@pytest.mark.parametrize("name", EXPECTED)
def test_airframe_loads_with_provenance_for_every_value(name):
    a = load_airframe(name)
    assert a.name == name and a.source
    assert all(isinstance(v, (int, float)) for v in a.params.values())
    if "MPC_THR_HOVER" in a.params:            # the firmware's hover guess must be the physics'
        assert a.params["MPC_THR_HOVER"] == pytest.approx(a.hover_throttle, abs=0.005)
    for key in PHYSICAL_KEYS:
        note = a.notes.get(key, "")
        assert note.split(" ")[0].rstrip(":") in ("paper", "chosen", "x500"), (key, note)
    assert "general" in a.notes


@pytest.mark.parametrize("name", EXPECTED)
def test_airframe_hovers_with_margin(name):
    a = load_airframe(name)
    assert 0.0 < a.hover_throttle < 1.0
    assert a.hover_throttle * a.max_total_thrust_n == pytest.approx(a.weight_n)
    if a.thrust_to_weight < 1.5:               # only where the paper forces it, and said so
        assert "thrust-to-weight" in a.notes["general"].lower()
        assert a.thrust_to_weight > 1.3


def test_seed_values_are_the_papers():
    s000, s001, s002, s003, s004 = (load_airframe(f"seed00{i}") for i in range(5))
    assert (s000.mass_kg, s000.inertia_kg_m2, s000.arm_length_m) == (0.8, (0.04212, 0.04212,
                                                                          0.08255), 0.12)
    assert (s001.mass_kg, s001.arm_length_m, s001.k_thrust_n_s2, s001.k_torque_nm_s2,
            s001.rotor_inertia_kg_m2, s001.rotor_max_rad_s) == (0.52, 0.232, 3.13e-5, 7.5e-7,
                                                                6e-5, 279.0)
    assert (s002.mass_kg, s002.inertia_kg_m2, s002.drag_rot_nm_s_rad) == (
        1.5, (0.03, 0.03, 0.04), (0.01, 0.01, 0.01))
    assert s002.max_total_thrust_n == pytest.approx(20.0, rel=1e-6)
    assert (s003.mass_kg, s003.inertia_kg_m2[0], s003.inertia_kg_m2[2],
            s003.rotor_inertia_kg_m2, s003.drag_lin_n_s_m[0]) == (0.486, 3.827e-3, 7.6566e-3,
                                                                  2.8385e-5, 5.567e-4)
    assert (s004.mass_kg, s004.inertia_kg_m2) == (2.0, (0.03, 0.03, 0.055))
    assert all(a.geometry == "+" for a in (s000, s001, s002, s003, s004))
    assert load_airframe("x500").geometry == "x"


def test_load_by_path_and_unknown_name(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_bytes((AIRFRAME_DIR / "x500.toml").read_bytes())
    assert load_airframe(path) == load_airframe("x500")
    with pytest.raises(AirframeError, match="no such airframe.*x500"):
        load_airframe("x5000")


def _error_for(tmp_path, edit) -> str:
    data = _raw("seed001")
    edit(data)
    path = tmp_path / "bad.toml"
    lines = []
    for k, v in data.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {v!r}".replace("(", "[").replace(")", "]").replace("'", '"'))
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(AirframeError) as info:
        load_airframe(path)
    assert str(path) in str(info.value)
    return str(info.value)


def test_misspelt_key_names_file_key_and_fix(tmp_path):
    msg = _error_for(tmp_path, lambda d: d.update(mas_kg=d.pop("mass_kg")))
    assert "'mas_kg'" in msg and "did you mean 'mass_kg'" in msg


@pytest.mark.parametrize("key, value, words", [
    ("mass_kg", -0.5, "must be > 0"),
    ("rotor_max_rad_s", 150.0, "hover impossible"),
    ("rotor_min_rad_s", 300.0, "rotor_min_rad_s"),
    ("rotor_min_rad_s", 250.0, "idle thrust exceeds the weight"),
    ("geometry", "h", "geometry"),
    ("inertia_kg_m2", [0.001, 0.001, 0.01], "exceeds the sum"),
    ("drag_lin_n_s_m", [0.1, 0.1], "3 numbers"),
    ("motor_tau_s", "fast", "not a finite number"),
])
def test_inconsistent_values_are_rejected(tmp_path, key, value, words):
    msg = _error_for(tmp_path, lambda d: d.update({key: value}))
    assert f"'{key}'" in msg and words in msg and "fix:" in msg


def test_missing_key_is_reported(tmp_path):
    msg = _error_for(tmp_path, lambda d: d.pop("motor_tau_s"))
    assert "'motor_tau_s'" in msg and "missing" in msg


def test_params_must_be_numbers_with_px4_names():
    data = dict(_raw("x500"), params={"MPC_THR_HOVER": 0.57})
    assert airframe_from_mapping(data).params == {"MPC_THR_HOVER": 0.57}
    with pytest.raises(AirframeError, match="params.MPC_THR_HOVER"):
        airframe_from_mapping(dict(data, params={"MPC_THR_HOVER": "half"}))
    with pytest.raises(AirframeError, match="1-16 characters"):
        airframe_from_mapping(dict(data, params={"A_VERY_LONG_PARAMETER": 1}))


def test_record_is_frozen_and_validates_on_replace():
    a = load_airframe("x500")
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.mass_kg = 3.0                                             # type: ignore[misc]
    with pytest.raises(AirframeError):
        dataclasses.replace(a, mass_kg=10.0)                        # cannot hover any more
    assert isinstance(dataclasses.replace(a, mass_kg=1.5), Airframe)
