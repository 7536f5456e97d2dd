"""The cascade shared by seed 004's payload laws (ftc004.py, bsmc004.py): payload -> cable ->
thrust vector -> attitude, with the three loops as hooks.

Source: 004_cf4a66b9fcae3b79.txt, "dynamics" paragraph (payload translation, swing and
vehicle rotation coupled through the cable tension; the payload's virtual control u_p "related
to the quadrotor's thrust vector"; u_p mapped to thrust F and torques tau). 004 prints only
the payload subsystem's error dynamics; the rest is reconstructed here on the standard
rigid-cable model (Sreenath, Lee and Kumar, "Geometric control and differential flatness of a
quadrotor UAV with a cable-suspended load", IEEE CDC 2013), written in NED:

    p_L = p_A + l r                  (r unit, from the attach point A down to the payload)
    m_L a_L = m_L g e3 - T r + Delta_L                               (payload translation)
    m_Q a_Q = m_Q g e3 + u_Q + T r                                   (vehicle, u_Q = -f b3)
    T = m_L / (m_L + m_Q) (-r . u_Q + m_Q l |r_dot|^2)               (taut-cable tension)
    l r_ddot = a_L - a_Q,  so  r_ddot = -(1 / (m_Q l)) (I - r r^T) u_Q - |r_dot|^2 r + Delta_q

(b3 the body down axis, f the collective thrust; the tension follows from the constraint
r . (a_L - a_Q) = -l |r_dot|^2.) The three loops, each with its own error, surface and (FTC)
observer:

1. Payload loop (004's subsystem): e = p_L - p_d, e_v = v_L - v_d; the hook returns the payload
   acceleration command a_cmd (NED, disturbance compensation included). The force the cable must
   put on the payload is F_d = m_L (a_cmd - g e3), hence the desired cable direction
   r_d = -F_d / |F_d| and tension T_d = -F_d . r (reconstruction: 004's "u_p related to the
   thrust vector").
2. Swing loop (004: "similar"; reconstructed): e_q = r - r_d, e_q_dot = r_dot - r_d_dot, with
   r_d, r_d_dot, r_d_ddot from a critically damped command filter on r_d (``rd_filter_rad_s``;
   r_d depends on the feedback, whose derivatives 004 does not give; the filter starts at the
   measured cable direction, so the first command carries no step in e_q). The hook returns the
   cable acceleration command r_ddot_cmd; the vehicle's force perpendicular to the cable is
   u_perp = -m_Q l (I - r r^T) r_ddot_cmd, and the part along the cable sets the tension:
   r . u_Q = -((m_Q + m_L) / m_L T_d - m_Q l |r_dot|^2) (the tension equation solved for T_d).
   The swing error is the 3-vector r - r_d (its component along r is second order in the
   angle): the swing angles of mavcore.model.payload are not needed by the law.
   A disturbance compensated in a_cmd (``payload_disturbance``: FTC's observer estimate d,
   m/s^2, a force m_L d on the payload) is a force on the payload, not on the pair: the sum of
   the two bodies' equations gives u_Q = (m_Q + m_L)(a - g e3) - m_L d, and the tension with d
   is T = m_L/(m_L + m_Q)(-r . u_Q + m_Q l |r_dot|^2 + m_Q r . d), the cable's acceleration
   r_ddot = -(I - r r^T)(u_Q / m_Q - d) / l - |r_dot|^2 r. Solving both for u_Q with
   a_cmd = a - d gives the rigid-pair terms above plus m_Q d (along and across the cable); without
   it the vehicle would push (m_Q + m_L) d, 4.3x the force (issue 13; tests/test_controllers_004.py).
   Two choices of FTC only (gains ``t_vertical``, ``f_vertical``; BSMC keeps the projections):
   the tension command T_d = -F_d,z / r_z keeps F_d's vertical part while the cable is not yet
   at r_d (instead of the projection -F_d . r, which loses (1 - cos) of the weight), and the
   thrust f = -u_Q,z / b3_z keeps u_Q's vertical part while the body lags b3_d (instead of
   -u_Q . b3): both stop the z sag while the cascade tilts hard to move the payload
   (reconstruction; PX4's tilt compensation of the thrust is the same idea).
3. Attitude loop (004: "similar"; reconstructed): b3_d = -u_Q / |u_Q| (tilt-limited to
   ``tilt_max_rad``), heading from the reference's yaw (mavcore.model.control_math's
   thrust_vector_attitude, PX4's bodyzToAttitude), f = -u_Q . b3 (the part along the current
   body axis, as Lee et al.'s SE(3) law). Attitude mode sends (f, R_d); torque mode runs the
   hook on the SO(3) errors e_R = 1/2 vee(R_d^T R - R^T R_d), e_W = W - R^T R_d W_d (W_d from
   finite differences of R_d, low-passed at ``wd_lp_hz``, as se3.py), which returns the body
   angular acceleration command; tau = J W_dot_cmd + W x J W, clamped to ``torque_frac`` of the
   model's authority (a saturated torque makes the mixer cut the collective thrust, PX4's
   airmode off, and the pair then drops).
   (e_R_dot = e_W is used, exact at e_R = 0: reconstruction.)
   Thrust priority (FTC's ``tau_headroom`` h > 0, torque mode; not in 004): the collective is
   capped at (1 - h) of the model's maximum and the torques scaled, direction kept, so that
   1/2 sum_j |tau_j| / tau_max_j <= min(1 - T, T) at the normalised collective T (the mix
   u_i = T + 1/2 sum_j +-tau_j of docs/onboard-control.md within [0, 1] for either geometry):
   no rotor saturates, so the mixer never cuts the collective for the torques. Without it the
   torque-mode attitude loop's saturating pitch torques (the first second, while the cascade
   tilts to move the payload) cut the thrust and the payload sagged 7 cm (issue 13).

The payload's state comes from ``est.payload`` (PayloadState, NED); the vehicle's from the
rest of the estimate; the reference is the payload's. Without ``est.payload`` the law raises
ValueError (the node checks before flying). Every update also feeds a FunnelMonitor with the
payload error against kappa(t) at the reference's time (funnel.py): the violation report.
"""
from __future__ import annotations

import math
from typing import Any

from mavcore.model.control_math import thrust_vector_attitude
from mavcore.model.payload import PayloadParams, PayloadState, cable_vector
from mavcore.model.rotation import (cross, dcm, matmul, matvec, transpose,
                                    vee_skew)

from .abftsmc import CommandFilter
from .base import (G_M_S2, AttitudeCommand, ModelParams, ReferenceSample, TorqueCommand,
                   VehicleEstimate, clamp, clean_estimate, clean_reference, dt_or, finite)
from .funnel import Funnel, FunnelMonitor, ViolationReport

V3 = tuple[float, float, float]
NO_PAYLOAD = ("needs the payload's state (est.payload is None): fly a payload law only on a "
              "vehicle that sends its payload's ODOMETRY")


def _v(x: Any) -> V3:
    return (finite(float(x[0])), finite(float(x[1])), finite(float(x[2])))


def clean_payload(p: PayloadState | None) -> PayloadState:
    """est.payload with non-finite fields set to 0; None raises the law's ValueError."""
    if p is None:
        raise ValueError(NO_PAYLOAD)
    return PayloadState(_v(p.pos_ned_m), _v(p.vel_ned_m_s))


def _dot(a: V3, b: V3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a: V3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def _perp(r: V3, v: V3) -> V3:
    """(I - r r^T) v."""
    d = _dot(r, v)
    return (v[0] - d * r[0], v[1] - d * r[1], v[2] - d * r[2])


def model_params_of(model_airframe: Any) -> tuple[ModelParams, V3]:
    """The law's airframe model and its linear rotational friction (N m s/rad)."""
    return (ModelParams.of(model_airframe),
            tuple(getattr(model_airframe, "drag_rot_nm_s_rad", (0.0, 0.0, 0.0))))


class PayloadCascade:
    """The three-loop cascade; subclasses give payload_accel, swing_accel, attitude_accel."""

    name = "payload_cascade"
    mode = "torque"

    def __init__(self, model: ModelParams, gains: Any, payload_model: PayloadParams,
                 k_rot: V3 = (0.0, 0.0, 0.0)) -> None:
        self.model, self.gains, self.payload_model, self.k_rot = model, gains, payload_model, k_rot
        self.funnel = Funnel(gains.kappa0_m, gains.kappa_inf_m, gains.kappa_decay_1_s)
        self.monitor = FunnelMonitor()
        self.rd_filter = CommandFilter(gains.rd_filter_rad_s, 3)
        # FTC's cascade options (FtcGains; a law without them, BSMC, has them off), read once
        self._t_vertical = bool(getattr(gains, "t_vertical", 0.0))
        self._f_vertical = bool(getattr(gains, "f_vertical", 0.0))
        self._tau_headroom = float(getattr(gains, "tau_headroom", 0.0))
        self.reset()

    # -- hooks -----------------------------------------------------------------------------
    def reset_loops(self) -> None:
        pass

    def payload_accel(self, t: float, e: V3, ev: V3, ref: ReferenceSample, state: dict,
                      dt: float) -> V3:
        raise NotImplementedError

    def swing_accel(self, eq: V3, eqd: V3, rdd_d: V3, state: dict, dt: float) -> V3:
        raise NotImplementedError

    def attitude_accel(self, e_r: V3, e_w: V3, ff: V3, state: dict, dt: float) -> V3:
        raise NotImplementedError

    def payload_disturbance(self) -> V3:
        """The disturbance on the payload (m/s^2, NED: force / m_L) that payload_accel's a_cmd
        compensates, so that the vehicle force carries it too (module doc); 0 without an
        observer."""
        return (0.0, 0.0, 0.0)

    # -- the cascade -------------------------------------------------------------------------
    def reset(self) -> None:
        self.monitor.reset()
        self.rd_filter.reset()
        self._prev_rd = None
        self._wd: V3 = (0.0, 0.0, 0.0)
        self._wd_dot: V3 = (0.0, 0.0, 0.0)
        self.last_thrust_n = self.model.mass_kg * G_M_S2
        self.last_torque_nm: V3 = (0.0, 0.0, 0.0)
        self.last_u_q: V3 = (0.0, 0.0, -self.model.mass_kg * G_M_S2)
        self.last_error_m: V3 = (0.0, 0.0, 0.0)
        self.last_kappa_m = self.funnel.kappa0_m
        self.reset_loops()

    def violation_report(self) -> ViolationReport:
        """Per axis: updates outside +-kappa(t) and the largest excess (m), since reset()."""
        return self.monitor.report()

    def _geometry(self, est: VehicleEstimate, pl: PayloadState) -> dict:
        R = dcm(est.q_wxyz)
        w = est.omega_frd_rad_s
        att = self.payload_model.attach_frd_m
        a_off = matvec(R, att)
        p_a = (est.pos_ned_m[0] + a_off[0], est.pos_ned_m[1] + a_off[1],
               est.pos_ned_m[2] + a_off[2])
        v_off = matvec(R, cross(w, att))
        v_a = (est.vel_ned_m_s[0] + v_off[0], est.vel_ned_m_s[1] + v_off[1],
               est.vel_ned_m_s[2] + v_off[2])
        r, dist = cable_vector(p_a, pl.pos_ned_m)
        dv = (pl.vel_ned_m_s[0] - v_a[0], pl.vel_ned_m_s[1] - v_a[1],
              pl.vel_ned_m_s[2] - v_a[2])
        dist = max(dist, 0.1 * self.payload_model.cable_length_m)
        rdot = tuple(c / dist for c in _perp(r, dv))
        b3 = (R[0][2], R[1][2], R[2][2])
        return {"R": R, "r": r, "rdot": rdot, "b3": b3, "w": w}

    def _tension(self, r: V3, rdot: V3, u_q: V3) -> float:
        """The model's taut-cable tension (N) for vehicle force u_Q (module docstring)."""
        mq, ml, l = self.model.mass_kg, self.payload_model.mass_kg, \
            self.payload_model.cable_length_m
        return max(0.0, ml / (ml + mq) * (-_dot(r, u_q) + mq * l * _dot(rdot, rdot)))

    def _thrust_vector(self, est: VehicleEstimate, ref: ReferenceSample, geo: dict,
                       dt: float) -> V3:
        g = self.gains
        pl = geo["payload"]
        t = ref.t_s
        e = tuple(pl.pos_ned_m[i] - ref.pos_ned_m[i] for i in range(3))
        ev = tuple(pl.vel_ned_m_s[i] - ref.vel_ned_m_s[i] for i in range(3))
        kappa = self.funnel.at(t)[0]
        self.monitor.observe(e, kappa)
        self.last_error_m, self.last_kappa_m = e, kappa   # type: ignore[assignment]
        a_cmd = self.payload_accel(t, e, ev, ref, geo, dt)
        n = _norm(a_cmd)
        if n > g.a_max_m_s2:
            a_cmd = tuple(c * g.a_max_m_s2 / n for c in a_cmd)
        ml, mq, l = self.payload_model.mass_kg, self.model.mass_kg, \
            self.payload_model.cable_length_m
        f_d = (ml * a_cmd[0], ml * a_cmd[1], ml * (a_cmd[2] - G_M_S2))
        nf = _norm(f_d)
        r_d = (0.0, 0.0, 1.0) if nf < 1e-9 else (-f_d[0] / nf, -f_d[1] / nf, -f_d[2] / nf)
        if self.rd_filter.x is None:   # starts at the cable's measured direction, at rest
            self.rd_filter.x = list(geo["r"])
        x, v, a = self.rd_filter.update(r_d, dt)
        nx = _norm(x)   # type: ignore[arg-type]
        r_df = (0.0, 0.0, 1.0) if nx < 1e-9 else tuple(c / nx for c in x)
        r, rdot = geo["r"], geo["rdot"]
        eq = tuple(r[i] - r_df[i] for i in range(3))
        eqd = tuple(rdot[i] - v[i] for i in range(3))
        rdd = self.swing_accel(eq, eqd, a, geo, dt)   # type: ignore[arg-type]
        u_perp = tuple(-mq * l * c for c in _perp(r, rdd))
        t_d = max(0.0, -_dot(f_d, r))
        if self._t_vertical and r[2] > 0.5:   # the tension whose vertical part
            t_d = max(0.0, -f_d[2] / r[2])                  # is F_d's (module doc)
        along = -((mq + ml) / ml * t_d - mq * l * _dot(rdot, rdot))
        d = self.payload_disturbance()   # the compensated force on the payload, per kg of it
        return tuple(u_perp[i] + along * r[i] + mq * d[i]          # type: ignore[return-value]
                     for i in range(3))

    def _prepare(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float):
        pl = clean_payload(est.payload)
        est, ref, dt = clean_estimate(est), clean_reference(ref), dt_or(dt_s)
        geo = self._geometry(est, pl)
        geo["payload"] = pl
        geo["est"] = est
        return est, ref, dt, geo

    def _thrust_and_attitude(self, est, ref, dt, geo):
        u_q = self._thrust_vector(est, ref, geo, dt)
        q_sp = thrust_vector_attitude(u_q, ref.yaw_rad, self.gains.tilt_max_rad)
        b3 = geo["b3"]
        f = -_dot(u_q, b3)
        if self._f_vertical and b3[2] > 0.5:   # u_Q's vertical part
            f = -u_q[2] / b3[2]                                       # at any tilt (doc)
        f = clamp(f, 0.0, self.model.max_total_thrust_n)
        self.last_u_q, self.last_thrust_n = u_q, f
        return f, q_sp

    def update(self, est: VehicleEstimate, ref: ReferenceSample, dt_s: float):
        est, ref, dt, geo = self._prepare(est, ref, dt_s)
        f, q_sp = self._thrust_and_attitude(est, ref, dt, geo)
        if self.mode == "attitude":
            return AttitudeCommand(f, q_sp, ref.yaw_rate_rad_s)
        g, J = self.gains, self.model.inertia_kg_m2
        R, w = geo["R"], geo["w"]
        Rd = dcm(q_sp)
        if self._prev_rd is not None:   # W_d from R_prev^T R_d ~ I + hat(W_d) dt (se3.py)
            raw = vee_skew(matmul(transpose(self._prev_rd), Rd))
            a = 1.0 - math.exp(-2.0 * math.pi * g.wd_lp_hz * dt)
            wd = tuple(self._wd[i] + a * (raw[i] / dt - self._wd[i]) for i in range(3))
            self._wd_dot = tuple((wd[i] - self._wd[i]) / dt for i in range(3))
            self._wd = wd                                            # type: ignore[assignment]
        self._prev_rd = Rd
        RtRd = matmul(transpose(R), Rd)
        e_r = vee_skew(matmul(transpose(Rd), R))
        wd_b = matvec(RtRd, self._wd)
        e_w = tuple(w[i] - wd_b[i] for i in range(3))
        hat = cross(w, wd_b)
        wdd_b = matvec(RtRd, self._wd_dot)
        ff = tuple(wdd_b[i] - hat[i] for i in range(3))   # d/dt (R^T R_d W_d), body
        wdot = self.attitude_accel(e_r, e_w, ff, geo, dt)  # type: ignore[arg-type]
        Jw = (J[0] * w[0], J[1] * w[1], J[2] * w[2])
        gyro = cross(w, Jw)
        tm = tuple(g.torque_frac * t for t in self.model.max_torque_frd_nm)
        tau = tuple(clamp(J[i] * wdot[i] + gyro[i] + self.k_rot[i] * w[i], -tm[i], tm[i])
                    for i in range(3))
        f, tau = self._thrust_priority(f, tau)
        self.last_torque_nm = tau                                    # type: ignore[assignment]
        self.last_thrust_n = f
        return TorqueCommand(f, tau)                                 # type: ignore[arg-type]

    def _thrust_priority(self, f: float, tau: V3) -> tuple[float, V3]:
        """FTC's ``tau_headroom`` h_min > 0: the torques scaled into the rotors' headroom left by
        the collective f (module doc), the collective lowered only so far that h_min of it
        remains; 0: unchanged (the mixer then cuts the collective when the torques saturate)."""
        h_min = self._tau_headroom
        if not h_min > 0.0:
            return f, tau
        fm, tm = self.model.max_total_thrust_n, self.model.max_torque_frd_nm
        t_norm = min(f / fm, 1.0 - h_min)
        need = 0.5 * sum(abs(tau[i]) / tm[i] for i in range(3))
        head = min(1.0 - t_norm, t_norm)
        if need > head > 0.0:
            tau = tuple(c * head / need for c in tau)              # type: ignore[assignment]
        return t_norm * fm, tau


__all__ = ["PayloadCascade", "clean_payload", "model_params_of", "NO_PAYLOAD"]
