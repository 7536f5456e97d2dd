"""Per-kind checks against the seed formulas (written here independently, in the seed's z-up frame
and converted by hand: north = x, east = -y, down = -(z + base), yaw = -yaw_zup)."""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

from mavcore.model.trajectories import TrajectoryError, make_trajectory
from mavcore.model.trajectories.quintic import SEGMENTS
from mavcore.model.trajectories.square import WAYPOINTS_ZUP_M

REPO = Path(__file__).resolve().parent.parent
ZERO3 = (0.0, 0.0, 0.0)


def _ned(x, y, z_up, base):
    return (x, -y, -(z_up + base))


def _close(a, b, tol=1e-12):
    return all(abs(p - q) <= tol * (1.0 + abs(q)) for p, q in zip(a, b))


# -- lemniscate (000 sec. 5) --------------------------------------------------------------------
@pytest.mark.parametrize("t", [0.0, 0.7, 2.5, 3.3, 5.0, 7.9, 10.0])
def test_lemniscate_matches_seed_000(t):
    traj = make_trajectory("lemniscate")
    th = math.pi * t / 5.0
    x = 6 * math.sin(th) * math.cos(th) / (1 + math.sin(th) ** 2)
    y = 4 * math.cos(th) / (1 + math.sin(th) ** 2)
    assert _close(traj.sample(t).pos_ned_m, _ned(x, y, math.sin(th), 2.0))
    assert traj.sample(t).yaw_rad == 0.0


def test_lemniscate_defaults_and_moving_start():
    traj = make_trajectory("lemniscate")
    assert traj.params.rate_rad_s == math.pi / 5 and traj.duration_s == 10.0
    s0 = traj.sample(0.0)
    # x' = 6 w cos(2 theta)/... = 6 w at theta = 0, z' = w: the paper's start is not at rest
    assert _close(s0.vel_ned_m_s, (6 * math.pi / 5, 0.0, -math.pi / 5))
    assert traj.start_sample().vel_ned_m_s == ZERO3
    # one full figure-eight: back to the start position at t = duration
    assert _close(traj.sample(10.0).pos_ned_m, s0.pos_ned_m, 1e-12)


# -- helix (004) --------------------------------------------------------------------------------
@pytest.mark.parametrize("t", [0.0, 1.0, 6.3, 12.6, 25.0])
def test_helix_matches_seed_004(t):
    s = make_trajectory("helix").sample(t)
    assert _close(s.pos_ned_m, _ned(0.5 * math.cos(0.5 * t), 0.5 * math.sin(0.5 * t), 0.1 * t, 1.0))
    assert _close(s.vel_ned_m_s, (-0.25 * math.sin(0.5 * t), -0.25 * math.cos(0.5 * t), -0.1))


# -- square (003 Table 2) -----------------------------------------------------------------------
def test_square_table_2_reconstruction():
    assert WAYPOINTS_ZUP_M == ((0.6, 0.6, 0.6), (0.3, 0.6, 0.6), (0.3, 0.3, 0.6),
                               (0.6, 0.3, 0.6), (0.6, 0.6, 0.6), (0.6, 0.6, 0.0))


@pytest.mark.parametrize("profile", ["smooth", "step"])
def test_square_at_rest_on_each_waypoint(profile):
    traj = make_trajectory("square", {"profile": profile})
    for i, (x, y, z) in enumerate(WAYPOINTS_ZUP_M):
        yaw = -0.5 if i < 5 else 0.0
        # smooth: reached blend_s = 5 s after the row time, held until the next row
        for t in (10.0 * i + 5.0, 10.0 * i + 7.5, 10.0 * i + 9.999):
            s = traj.sample(t)
            assert _close(s.pos_ned_m, _ned(x, y, z, 0.0)) and s.yaw_rad == yaw
            assert s[2:6] == (ZERO3,) * 4 and s.yaw_rate_rad_s == s.yaw_acc_rad_s2 == 0.0


def test_square_step_switches_at_row_times_and_smooth_blends():
    step = make_trajectory("square", {"profile": "step"})
    smooth = make_trajectory("square")
    for i in range(1, 6):
        t = 10.0 * i
        prev, new = (_ned(*WAYPOINTS_ZUP_M[j], 0.0) for j in (i - 1, i))
        assert _close(step.sample(t).pos_ned_m, new)
        assert _close(step.sample(t - 1e-9).pos_ned_m, prev)
        assert _close(smooth.sample(t).pos_ned_m, prev)        # blends start at the row time
        mid = smooth.sample(t + 2.5)                           # p(1/2) = 1/2 by symmetry
        assert _close(mid.pos_ned_m, tuple((a + b) / 2 for a, b in zip(prev, new)))
        # p'(1/2) = 315/128 (peak of the 9th-order blend): speed = |delta| p' / blend_s
        dist = math.dist(prev, new)
        assert math.isclose(math.hypot(*mid.vel_ned_m_s), dist * 315 / 128 / 5.0, rel_tol=1e-12)
    landing = smooth.sample(52.5)
    assert math.isclose(landing.yaw_rad, -0.25) and landing.yaw_rate_rad_s > 0.0


def test_square_blend_longer_than_segment_is_rejected():
    with pytest.raises(TrajectoryError, match="blend_s"):
        make_trajectory("square", {"blend_s": "11"})


# -- quintic (001 eq. 27) -----------------------------------------------------------------------
def _f(tau):
    return 10 * tau ** 3 - 15 * tau ** 4 + 6 * tau ** 5


@pytest.mark.parametrize("segment", list(SEGMENTS))
def test_quintic_rest_at_both_ends(segment):
    traj = make_trajectory("quintic", {"segment": segment})
    for t in (0.0, traj.duration_s):
        s = traj.sample(t)
        assert max(map(abs, s.vel_ned_m_s + s.acc_ned_m_s2)) < 1e-12
        assert s.pos_ned_m == traj.sample(-1.0 if t == 0.0 else t + 1.0).pos_ned_m


@pytest.mark.parametrize("segment,t_frac", [(s, f) for s in SEGMENTS for f in (0.2, 0.5, 0.9)])
def test_quintic_matches_seed_001(segment, t_frac):
    seg = SEGMENTS[segment]
    traj = make_trajectory("quintic", {"segment": segment})
    f = _f(t_frac)
    if segment == "circle":   # eq. 33
        ang = 2 * math.pi * f + math.pi
        x, y, z = 20 * math.cos(ang) + 20, 20 * math.sin(ang), 25.0
    else:                     # eqs. 30, 32 and the 3-D line A -> B
        x = y = seg.distance_m * f
        z = seg.height_m * f
    t = t_frac * seg.duration_s
    assert _close(traj.sample(t).pos_ned_m, _ned(x, y, z, seg.base_altitude_m), 1e-11)


def test_quintic_paper_numbers():
    take_off = make_trajectory("quintic")
    assert take_off.sample(5.0).pos_ned_m == (0.0, 0.0, -10.0)       # h_d = 10 m in T = 5 s
    assert math.isclose(take_off.sample(2.5).vel_ned_m_s[2], -10 * 1.875 / 5)   # f'(1/2) = 15/8
    line = make_trajectory("quintic", {"segment": "line_3d"})
    assert _close(line.sample(15.0).pos_ned_m, (100.0, -100.0, -12.0))  # B, 2 m base altitude
    circle = make_trajectory("quintic", {"segment": "circle"})
    assert _close(circle.sample(10.0).pos_ned_m, (40.0, 0.0, -25.0))    # X in [0, 2R]
    assert _close(circle.sample(20.0).pos_ned_m, circle.sample(0.0).pos_ned_m, 1e-12)


def test_quintic_resolves_segment_defaults_into_params():
    traj = make_trajectory("quintic", {"segment": "xy_long", "distance_m": "50"})
    p = traj.params
    assert (traj.duration_s, p.distance_m, p.base_altitude_m) == (15.0, 50.0, 2.0)
    assert None not in traj.to_spec()["params"].values()


# -- circle and hover ---------------------------------------------------------------------------
def _benchmark_circle():
    path = REPO / "benchmarks" / "common.py"
    spec = importlib.util.spec_from_file_location("_bench_common", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_circle_defaults_match_the_benchmark_job():
    bench = _benchmark_circle()
    traj = make_trajectory("circle")
    assert traj.duration_s == bench.CIRCLE_DURATION_S
    for t in (0.0, 0.3, 1.7, 4.2, 11.0, 20.0):
        ref, s = bench.circle_ref_ned(t), traj.sample(t)
        assert _close(s.pos_ned_m, ref.pos_ned_m) and _close(s.vel_ned_m_s, ref.vel_ned_m_s)
        assert _close(s.acc_ned_m_s2, ref.acc_ned_m_s2)


def test_circle_tangent_heading_follows_the_velocity():
    traj = make_trajectory("circle", {"heading": "tangent", "centre_north_m": "3"})
    for t in (0.0, 1.1, 2.6, 4.9, 13.0):
        s = traj.sample(t)
        heading = math.atan2(s.vel_ned_m_s[1], s.vel_ned_m_s[0])
        assert abs(math.remainder(s.yaw_rad - heading, 2 * math.pi)) < 1e-12
        assert s.yaw_rate_rad_s == -2 * math.pi / 5.0


def test_hover_holds_its_point():
    traj = make_trajectory("hover", {"north_m": "1.5", "yaw_rad": "0.3"}, base_altitude_m=4.0)
    for t in (0.0, 3.0, 10.0, 50.0):
        s = traj.sample(t)
        assert s.pos_ned_m == (1.5, 0.0, -4.0) and s.yaw_rad == 0.3 and s.vel_ned_m_s == ZERO3


# -- base altitude ------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["lemniscate", "helix", "square", "quintic", "circle", "hover"])
def test_base_altitude_shifts_only_down(kind):
    low, high = make_trajectory(kind), make_trajectory(kind, base_altitude_m=7.0)
    assert high.params.base_altitude_m == 7.0
    shift = 7.0 - low.params.base_altitude_m
    for t in (0.0, 1.3, low.duration_s):
        a, b = low.sample(t), high.sample(t)
        assert a.pos_ned_m[:2] == b.pos_ned_m[:2]
        assert math.isclose(b.pos_ned_m[2], a.pos_ned_m[2] - shift, abs_tol=1e-12)
        assert a[2:] == b[2:]
    explicit = make_trajectory(kind, {"base_altitude_m": "3"}, base_altitude_m=7.0)
    assert explicit.params.base_altitude_m == 3.0    # the explicit --set wins
