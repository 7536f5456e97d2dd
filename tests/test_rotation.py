"""mavcore.model.rotation against scipy.spatial.transform.Rotation, on seeded random inputs.

Mapping between the two (stated once, used by every test below):

- our q = (w, x, y, z) is scipy's quaternion [x, y, z, w] (scipy's default scalar-last order);
  both are Hamilton quaternions and both rotate vectors actively, so R(q) (body FRD -> NED,
  v_ned = R(q) v_frd) is Rotation.from_quat([x, y, z, w]).as_matrix();
- q_mul(a, b) is Rotation(a) * Rotation(b) (scipy composes right to left: b applied first);
- our Euler angles (roll, pitch, yaw), R = Rz(yaw) Ry(pitch) Rx(roll), are scipy's intrinsic
  "ZYX" sequence with the angles in the order [yaw, pitch, roll];
- an axis and angle are scipy's rotation vector angle * axis / |axis|.

Quaternions are compared up to sign where the two libraries may legitimately differ (q and -q
are one rotation); everything else is compared exactly up to rounding.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mavcore.model import rotation as R

N = 200
TOL = 1e-12


def _rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def _ours(r: Rotation) -> tuple[float, float, float, float]:
    x, y, z, w = r.as_quat()
    return (float(w), float(x), float(y), float(z))


def _scipy(q) -> Rotation:
    w, x, y, z = q
    return Rotation.from_quat([x, y, z, w])


def _same_rotation(q, r: Rotation, tol: float = TOL) -> None:
    """q and r are one rotation: equal quaternions up to sign."""
    want = np.array(_ours(r))
    got = np.array(q)
    sign = 1.0 if float(np.dot(got, want)) >= 0.0 else -1.0
    np.testing.assert_allclose(got, sign * want, rtol=0, atol=tol)


def _rotations(seed: int = 0, n: int = N) -> list[Rotation]:
    return list(Rotation.random(n, random_state=_rng(seed)))


def _vectors(seed: int, n: int = N, scale: float = 10.0) -> np.ndarray:
    return _rng(seed).uniform(-scale, scale, size=(n, 3))


def test_product_is_scipy_composition():
    for ra, rb in zip(_rotations(1), _rotations(2)):
        _same_rotation(R.q_mul(_ours(ra), _ours(rb)), ra * rb)


def test_conjugate_is_the_inverse():
    for r in _rotations(3):
        _same_rotation(R.q_conj(_ours(r)), r.inv())


def test_rotating_vectors_both_ways():
    for r, v in zip(_rotations(4), _vectors(5)):
        q = _ours(r)
        np.testing.assert_allclose(R.rotate_frd_to_ned(q, tuple(v)), r.apply(v), atol=1e-11)
        np.testing.assert_allclose(R.rotate_ned_to_frd(q, tuple(v)), r.apply(v, inverse=True),
                                   atol=1e-11)


def test_dcm_rows_columns_and_their_quaternion():
    for r in _rotations(6):
        q, m = _ours(r), r.as_matrix()
        np.testing.assert_allclose(R.dcm(q), m, atol=TOL)
        np.testing.assert_allclose(R.dcm_z(q), m[:, 2], atol=TOL)          # body z in NED
        np.testing.assert_allclose(R.world_z_in_body(q), m[2, :], atol=TOL)  # NED z in FRD
        _same_rotation(R.q_from_dcm(tuple(map(tuple, m))), r)
        _same_rotation(R.q_from_dcm_columns(*(tuple(m[:, j]) for j in range(3))), r)


def test_dcm_columns_near_each_branch_of_the_trace_test():
    """PX4's Quaternion(Dcm) takes one of four branches by the largest diagonal term: rotations
    by nearly pi about each axis reach the other three."""
    for axis in np.eye(3):
        for angle in (math.pi - 1e-3, math.pi, 2.0):
            r = Rotation.from_rotvec(angle * axis)
            m = r.as_matrix()
            _same_rotation(R.q_from_dcm_columns(*(tuple(m[:, j]) for j in range(3))), r)


def test_from_and_to_euler_zyx():
    rng = _rng(7)
    for roll, pitch, yaw in zip(rng.uniform(-math.pi, math.pi, N),
                                rng.uniform(-1.5, 1.5, N), rng.uniform(-math.pi, math.pi, N)):
        r = Rotation.from_euler("ZYX", [yaw, pitch, roll])
        _same_rotation(R.q_from_euler(roll, pitch, yaw), r)
        got = R.q_to_euler(_ours(r))
        np.testing.assert_allclose(got, r.as_euler("ZYX")[::-1], atol=1e-9)
        assert R.yaw_of(_ours(r)) == pytest.approx(r.as_euler("ZYX")[0], abs=1e-9)


def test_euler_extremes_keep_pitch_in_range():
    """At pitch = +-pi/2 rounding can push the asin argument past 1: it is clamped, not NaN."""
    for pitch in (math.pi / 2, -math.pi / 2):
        _, got, _ = R.q_to_euler(R.q_from_euler(0.3, pitch, -0.7))
        assert got == pytest.approx(pitch, abs=1e-7)


def test_from_axis_angle():
    rng = _rng(8)
    for axis, angle in zip(_vectors(9), rng.uniform(-2 * math.pi, 2 * math.pi, N)):
        want = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis))
        _same_rotation(R.q_from_axis_angle(tuple(axis), angle), want)
    with pytest.raises(ValueError, match="non-zero"):
        R.q_from_axis_angle((0.0, 0.0, 0.0), 1.0)


def test_from_two_vectors_is_the_shortest_rotation():
    for src, dst in zip(_vectors(10), _vectors(11)):
        axis = np.cross(src, dst)
        cos = np.dot(src, dst) / (np.linalg.norm(src) * np.linalg.norm(dst))
        angle = math.acos(max(-1.0, min(1.0, cos)))
        want = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis))
        _same_rotation(R.q_from_two_vectors(tuple(src), tuple(dst)), want, tol=1e-10)


@pytest.mark.parametrize("src", [(1.0, 0.0, 0.0), (0.0, -2.0, 0.0), (0.3, 0.2, -5.0),
                                 (1.0, 1.0, 1.0)])
def test_from_opposite_vectors_turns_half_way_about_a_perpendicular_axis(src):
    q = R.q_from_two_vectors(src, tuple(-c for c in src))
    r = _scipy(q)
    assert r.magnitude() == pytest.approx(math.pi, abs=1e-12)
    assert float(np.dot(r.as_rotvec(), src)) == pytest.approx(0.0, abs=1e-9)
    n = np.linalg.norm(src)
    np.testing.assert_allclose(r.apply(np.array(src) / n), -np.array(src) / n, atol=1e-12)


def test_angle_between():
    for ra, rb in zip(_rotations(12), _rotations(13)):
        want = (ra.inv() * rb).magnitude()
        assert R.q_angle_between(_ours(ra), _ours(rb)) == pytest.approx(want, abs=1e-12)


def test_angle_between_is_accurate_for_tiny_angles():
    """The atan2 form keeps every digit where 2 acos(|w|) would lose half of them."""
    r0 = Rotation.from_euler("ZYX", [1.0, -0.3, 0.2])
    for angle in (1e-4, 1e-7, 1e-10):
        r1 = r0 * Rotation.from_rotvec(angle * np.array([1.0, 2.0, -0.5]) / math.sqrt(5.25))
        assert R.q_angle_between(_ours(r0), _ours(r1)) == pytest.approx(angle, rel=1e-6)


def test_canonical_matches_scipy_and_is_the_same_rotation():
    for r in _rotations(14):
        for q in (_ours(r), tuple(-c for c in _ours(r))):
            x, y, z, w = _scipy(q).as_quat(canonical=True)
            np.testing.assert_allclose(R.q_canonical(q), (w, x, y, z), atol=1e-15)
            assert R.q_canonical(q)[0] >= 0.0
    # w = 0: the first non-zero of x, y, z decides, as in PX4's canonical()
    assert R.q_canonical((0.0, 0.0, -1.0, 0.0)) == (-0.0, -0.0, 1.0, -0.0)
    assert R.q_canonical((0.0, 0.0, 1.0, 0.0)) == (0.0, 0.0, 1.0, 0.0)


def test_antipodal_quaternions_are_one_rotation():
    for r, v in zip(_rotations(15), _vectors(16)):
        q = _ours(r)
        neg = tuple(-c for c in q)
        np.testing.assert_allclose(R.dcm(neg), r.as_matrix(), atol=TOL)
        np.testing.assert_allclose(R.rotate_frd_to_ned(neg, tuple(v)), r.apply(v), atol=1e-11)
        assert R.q_angle_between(q, neg) == pytest.approx(0.0, abs=1e-12)
        np.testing.assert_allclose(R.q_to_euler(neg), r.as_euler("ZYX")[::-1], atol=1e-9)


def test_normalize_and_norm():
    rng = _rng(17)
    for raw in rng.uniform(-3.0, 3.0, size=(N, 4)):
        q = R.q_normalize(tuple(raw))
        assert R.q_norm(q) == pytest.approx(1.0, abs=1e-15)
        _same_rotation(q, Rotation.from_quat([raw[1], raw[2], raw[3], raw[0]]))
    # unusable input: identity (a safe, level attitude), as the attitude controller needs
    for bad in ((0.0, 0.0, 0.0, 0.0), (math.nan, 0.0, 0.0, 1.0), (math.inf, 0.0, 0.0, 0.0)):
        assert R.q_normalize(bad) == (1.0, 0.0, 0.0, 0.0)


def test_euler_rates_are_the_derivative_of_scipy_euler_angles():
    """euler_rates(phi, theta, omega) = d/dt of the ZYX angles while the body turns at omega
    (FRD): central differences of scipy's angles of R(t) = R0 exp(t [omega]x)."""
    rng = _rng(18)
    h = 1e-6
    for r0, w in zip(_rotations(19, 50), rng.uniform(-3.0, 3.0, size=(50, 3))):
        yaw, pitch, roll = r0.as_euler("ZYX")
        if abs(math.cos(pitch)) < 0.1:
            continue   # near gimbal lock the finite difference itself is ill-conditioned
        plus = (r0 * Rotation.from_rotvec(h * w)).as_euler("ZYX")[::-1]
        minus = (r0 * Rotation.from_rotvec(-h * w)).as_euler("ZYX")[::-1]
        diff = (plus - minus + math.pi) % (2 * math.pi) - math.pi
        np.testing.assert_allclose(R.euler_rates(roll, pitch, tuple(w)), diff / (2 * h),
                                   atol=1e-5)


def test_vector_and_matrix_helpers_against_numpy():
    a, b = _vectors(20), _vectors(21)
    for u, v, ra, rb in zip(a, b, _rotations(22), _rotations(23)):
        np.testing.assert_allclose(R.cross(tuple(u), tuple(v)), np.cross(u, v), atol=1e-12)
        assert R.dot(tuple(u), tuple(v)) == pytest.approx(float(np.dot(u, v)), abs=1e-12)
        assert R.norm(tuple(u)) == pytest.approx(float(np.linalg.norm(u)), abs=1e-12)
        ma, mb = ra.as_matrix(), rb.as_matrix()
        ta, tb = tuple(map(tuple, ma)), tuple(map(tuple, mb))
        np.testing.assert_allclose(R.matmul(ta, tb), ma @ mb, atol=1e-14)
        np.testing.assert_allclose(R.matvec(ta, tuple(u)), ma @ u, atol=1e-12)
        np.testing.assert_allclose(R.transpose(ta), ma.T, atol=0)
        # vee of the skew part of a rotation matrix is sin(angle) * axis (SE(3) attitude error)
        rel = (ra.inv() * rb).as_rotvec()
        angle = np.linalg.norm(rel)
        np.testing.assert_allclose(R.vee_skew(R.matmul(R.transpose(ta), tb)),
                                   math.sin(angle) * rel / angle, atol=1e-12)
