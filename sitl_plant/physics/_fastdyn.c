/* C accelerator for sitl_plant.physics.dynamics: the same derivative, RK4 step, quaternion
 * renormalisation and ground contact as the pure-Python reference, operation for operation, so
 * that both agree to rounding.  The model and its equations are documented in dynamics.py (seed
 * 001 eq. (1), seed 003 eq. (5)); the packed coefficient layout is dynamics.coefficients().
 *
 * step_n(state, motor_cmd, dt_s, n, coeffs, ext, state_type, mu_ground, g) -> state_type
 *   state: VehicleState-like (5 sequences: 3, 3, 4, 3, 4 floats); motor_cmd: 4 floats;
 *   coeffs: 31 floats; ext: ExternalInput-like (3 sequences of 3 floats); state_type: a tuple
 *   subclass built from five tuples (VehicleState).
 * derivative(x17, omega_cmd4, coeffs, ext9) -> list of 17 floats (for the agreement tests).
 * step_n_payload(state, payload, motor_cmd, dt_s, n, coeffs, ext, pcoeffs, pforce, state_type,
 *                payload_type, mu_ground, g) -> (state_type, payload_type)
 *   the same with seed 004's cable-suspended payload (sitl_plant/physics/payload.py, the
 *   reference): payload = PayloadState-like (2 sequences of 3 floats), pcoeffs = 8 floats
 *   (payload.payload_coefficients), pforce = 3 floats (external force on the payload, NED, N);
 *   the joint state is 23 floats.
 * derivative_payload(x23, omega_cmd4, coeffs, ext9, pcoeffs8, pforce3, g) -> list of 23 floats.
 *
 * Only the CPython C API and libm are used.  Floating-point contraction (FMA) is disabled so
 * the arithmetic matches Python's, which never fuses.
 */
#include "../_accel.h"   /* CPython, libm, FMA off, read_doubles */

#define NX 17
#define NC 31
#define NJ 23   /* joint state with the payload: vehicle 17 + payload position, velocity */
#define NP 8    /* payload coefficients: m_l, l, attach FRD (3), drag, stiffness, damping */

static void deriv(const double *x, const double *oc, const double *c, const double *e,
                  double *d)
{
    const double vx = x[3], vy = x[4], vz = x[5];
    const double qw = x[6], qx = x[7], qy = x[8], qz = x[9];
    const double wx = x[10], wy = x[11], wz = x[12];
    const double r1 = x[13], r2 = x[14], r3 = x[15], r4 = x[16];
    const double m = c[0], ixx = c[1], iyy = c[2], izz = c[3], kt = c[4], jr = c[5];
    const double tau = c[6];
    const double t1 = kt * r1 * r1, t2 = kt * r2 * r2, t3 = kt * r3 * r3, t4 = kt * r4 * r4;
    const double thrust = t1 + t2 + t3 + t4;
    const double bx = 2.0 * (qx * qz + qw * qy);
    const double by = 2.0 * (qy * qz - qw * qx);
    const double bz = 1.0 - 2.0 * (qx * qx + qy * qy);
    const double tx = c[15] * t1 + c[19] * t2 + c[23] * t3 + c[27] * t4 + e[6] - c[12] * wx;
    const double ty = c[16] * t1 + c[20] * t2 + c[24] * t3 + c[28] * t4 + e[7] - c[13] * wy;
    const double tz = c[17] * t1 + c[21] * t2 + c[25] * t3 + c[29] * t4 + e[8] - c[14] * wz;
    const double lx = ixx * wx, ly = iyy * wy;
    const double lz = izz * wz + jr * (c[18] * r1 + c[22] * r2 + c[26] * r3 + c[30] * r4);
    const double g = c[NC];   /* gravity, appended by the caller */

    d[0] = vx;
    d[1] = vy;
    d[2] = vz;
    d[3] = (-thrust * bx - c[9] * (vx - e[0]) + e[3]) / m;
    d[4] = (-thrust * by - c[10] * (vy - e[1]) + e[4]) / m;
    d[5] = (-thrust * bz - c[11] * (vz - e[2]) + e[5]) / m + g;
    d[6] = 0.5 * (-qx * wx - qy * wy - qz * wz);
    d[7] = 0.5 * (qw * wx + qy * wz - qz * wy);
    d[8] = 0.5 * (qw * wy - qx * wz + qz * wx);
    d[9] = 0.5 * (qw * wz + qx * wy - qy * wx);
    d[10] = (tx - (wy * lz - wz * ly)) / ixx;
    d[11] = (ty - (wz * lx - wx * lz)) / iyy;
    d[12] = (tz - (wx * ly - wy * lx)) / izz;
    d[13] = (oc[0] - r1) / tau;
    d[14] = (oc[1] - r2) / tau;
    d[15] = (oc[2] - r3) / tau;
    d[16] = (oc[3] - r4) / tau;
}

static void rk4(double *x, const double *oc, const double *c, const double *e, double h)
{
    double k1[NX], k2[NX], k3[NX], k4[NX], t[NX];
    const double hh = 0.5 * h, h6 = h / 6.0;
    int i;
    deriv(x, oc, c, e, k1);
    for (i = 0; i < NX; i++) t[i] = x[i] + hh * k1[i];
    deriv(t, oc, c, e, k2);
    for (i = 0; i < NX; i++) t[i] = x[i] + hh * k2[i];
    deriv(t, oc, c, e, k3);
    for (i = 0; i < NX; i++) t[i] = x[i] + h * k3[i];
    deriv(t, oc, c, e, k4);
    for (i = 0; i < NX; i++) x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* prev: the state before the step (heading and, under static friction, horizontal position
 * are held from there), as in dynamics._normalise_and_contact. */
static void normalise_and_contact(double *x, const double *prev, const double *c,
                                  const double *e, double dt, double mu)
{
    const double n = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
    double qw, qx, qy, qz, kt, thrust, bz, f_down, yaw, dv, vh, k;
    x[6] /= n;
    x[7] /= n;
    x[8] /= n;
    x[9] /= n;
    if (x[2] < 0.0) return;
    x[2] = 0.0;
    if (x[5] > 0.0) x[5] = 0.0;
    kt = c[4];
    thrust = kt * x[13] * x[13] + kt * x[14] * x[14] + kt * x[15] * x[15] + kt * x[16] * x[16];
    bz = 1.0 - 2.0 * (x[7] * x[7] + x[8] * x[8]);
    f_down = -thrust * bz - c[11] * (x[5] - e[2]) + e[5] + c[0] * c[NC];
    if (f_down >= 0.0) {
        qw = prev[6]; qx = prev[7]; qy = prev[8]; qz = prev[9];
        yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz));
        x[6] = cos(0.5 * yaw);
        x[7] = 0.0;
        x[8] = 0.0;
        x[9] = sin(0.5 * yaw);
        x[10] = 0.0;
        x[11] = 0.0;
        x[12] = 0.0;
        dv = mu * f_down / c[0] * dt;
        vh = sqrt(x[3] * x[3] + x[4] * x[4]);
        if (vh <= dv) {
            x[0] = prev[0];
            x[1] = prev[1];
            x[3] = 0.0;
            x[4] = 0.0;
        } else {
            k = (vh - dv) / vh;
            x[3] *= k;
            x[4] *= k;
        }
    }
}


/* ---- seed 004's payload: the same operations as sitl_plant/physics/payload.py -------------- */

/* The cable's pull on the vehicle: w = force NED at the attach point (3), torque FRD (3);
 * zeros when slack (payload._cable). */
static void cable(const double *x, const double *pc, double *w)
{
    const double ax = pc[2], ay = pc[3], az = pc[4];
    const int at_cm = ax == 0.0 && ay == 0.0 && az == 0.0;
    double r00 = 0, r01 = 0, r02 = 0, r10 = 0, r11 = 0, r12 = 0, r20 = 0, r21 = 0, r22 = 0;
    double dx, dy, dz, dist, inv, ux, uy, uz, d_dot, tension, fx, fy, fz, bx, by, bz;
    int i;
    if (at_cm) {
        dx = x[17] - x[0];
        dy = x[18] - x[1];
        dz = x[19] - x[2];
    } else {
        const double qw = x[6], qx = x[7], qy = x[8], qz = x[9];
        r00 = 1.0 - 2.0 * (qy * qy + qz * qz);
        r01 = 2.0 * (qx * qy - qw * qz);
        r02 = 2.0 * (qx * qz + qw * qy);
        r10 = 2.0 * (qx * qy + qw * qz);
        r11 = 1.0 - 2.0 * (qx * qx + qz * qz);
        r12 = 2.0 * (qy * qz - qw * qx);
        r20 = 2.0 * (qx * qz - qw * qy);
        r21 = 2.0 * (qy * qz + qw * qx);
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy);
        dx = x[17] - (x[0] + (r00 * ax + r01 * ay + r02 * az));
        dy = x[18] - (x[1] + (r10 * ax + r11 * ay + r12 * az));
        dz = x[19] - (x[2] + (r20 * ax + r21 * ay + r22 * az));
    }
    dist = sqrt(dx * dx + dy * dy + dz * dz);
    if (!(dist > pc[1])) {
        for (i = 0; i < 6; i++) w[i] = 0.0;
        return;
    }
    inv = 1.0 / dist;
    ux = dx * inv;
    uy = dy * inv;
    uz = dz * inv;
    if (at_cm) {
        d_dot = ux * (x[20] - x[3]) + uy * (x[21] - x[4]) + uz * (x[22] - x[5]);
    } else {
        const double wx = x[10], wy = x[11], wz = x[12];
        const double cx = wy * az - wz * ay, cy = wz * ax - wx * az, cz = wx * ay - wy * ax;
        d_dot = (ux * (x[20] - (x[3] + (r00 * cx + r01 * cy + r02 * cz)))
                 + uy * (x[21] - (x[4] + (r10 * cx + r11 * cy + r12 * cz)))
                 + uz * (x[22] - (x[5] + (r20 * cx + r21 * cy + r22 * cz))));
    }
    tension = pc[6] * (dist - pc[1]) + pc[7] * d_dot;
    if (!(tension > 0.0)) {
        for (i = 0; i < 6; i++) w[i] = 0.0;
        return;
    }
    fx = tension * ux;
    fy = tension * uy;
    fz = tension * uz;
    w[0] = fx;
    w[1] = fy;
    w[2] = fz;
    if (at_cm) {
        w[3] = 0.0;
        w[4] = 0.0;
        w[5] = 0.0;
        return;
    }
    bx = r00 * fx + r10 * fy + r20 * fz;
    by = r01 * fx + r11 * fy + r21 * fz;
    bz = r02 * fx + r12 * fy + r22 * fz;
    w[3] = ay * bz - az * by;
    w[4] = az * bx - ax * bz;
    w[5] = ax * by - ay * bx;
}

static void with_wrench(const double *e, const double *w, double *ev)
{
    ev[0] = e[0];
    ev[1] = e[1];
    ev[2] = e[2];
    ev[3] = e[3] + w[0];
    ev[4] = e[4] + w[1];
    ev[5] = e[5] + w[2];
    ev[6] = e[6] + w[3];
    ev[7] = e[7] + w[4];
    ev[8] = e[8] + w[5];
}

static void joint_deriv(const double *x, const double *oc, const double *c, const double *e,
                        const double *pc, const double *pf, double *d)
{
    double w[6], ev[9];
    const double inv_m = 1.0 / pc[0];
    cable(x, pc, w);
    with_wrench(e, w, ev);
    deriv(x, oc, c, ev, d);
    d[17] = x[20];
    d[18] = x[21];
    d[19] = x[22];
    d[20] = (-w[0] - pc[5] * (x[20] - e[0]) + pf[0]) * inv_m;
    d[21] = (-w[1] - pc[5] * (x[21] - e[1]) + pf[1]) * inv_m;
    d[22] = (-w[2] - pc[5] * (x[22] - e[2]) + pf[2]) * inv_m + c[NC];
}

static void rk4_joint(double *x, const double *oc, const double *c, const double *e,
                      const double *pc, const double *pf, double h)
{
    double k1[NJ], k2[NJ], k3[NJ], k4[NJ], t[NJ];
    const double hh = 0.5 * h, h6 = h / 6.0;
    int i;
    joint_deriv(x, oc, c, e, pc, pf, k1);
    for (i = 0; i < NJ; i++) t[i] = x[i] + hh * k1[i];
    joint_deriv(t, oc, c, e, pc, pf, k2);
    for (i = 0; i < NJ; i++) t[i] = x[i] + hh * k2[i];
    joint_deriv(t, oc, c, e, pc, pf, k3);
    for (i = 0; i < NJ; i++) t[i] = x[i] + h * k3[i];
    joint_deriv(t, oc, c, e, pc, pf, k4);
    for (i = 0; i < NJ; i++) x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* payload._payload_contact: f_down_cable = the cable's force on the payload along NED z. */
static void payload_contact(double *x, const double *prev, double f_down_cable, const double *e,
                            const double *pc, const double *pf, double dt, double mu, double g)
{
    double f_down, dv, vh, k;
    if (x[19] < 0.0) return;
    x[19] = 0.0;
    if (x[22] > 0.0) x[22] = 0.0;
    f_down = f_down_cable - pc[5] * (x[22] - e[2]) + pf[2] + pc[0] * g;
    if (f_down >= 0.0) {
        dv = mu * f_down / pc[0] * dt;
        vh = sqrt(x[20] * x[20] + x[21] * x[21]);
        if (vh <= dv) {
            x[17] = prev[17];
            x[18] = prev[18];
            x[20] = 0.0;
            x[21] = 0.0;
        } else {
            k = (vh - dv) / vh;
            x[20] *= k;
            x[21] *= k;
        }
    }
}

static void joint_contacts(double *x, const double *prev, const double *c, const double *e,
                           const double *pc, const double *pf, double dt, double mu)
{
    double w[6], ev[9];
    cable(x, pc, w);
    with_wrench(e, w, ev);
    normalise_and_contact(x, prev, c, ev, dt, mu);
    payload_contact(x, prev, -w[2], e, pc, pf, dt, mu, c[NC]);
}

static double omega_cmd(double u, double w_min, double w_max)
{
    double w;
    if (u > 0.0) {   /* false for NaN: a bad command stops the motor, as in Python */
        w = (u < 1.0) ? w_max * sqrt(u) : w_max;
        return (w > w_min) ? w : w_min;
    }
    return 0.0;
}

/* Read exactly n floats from a sequence into out; 0 on success, -1 with an exception set. */
/* Read a sequence of sequences with the given lengths, concatenated into out. */
static int read_nested(PyObject *seq, Py_ssize_t nparts, const Py_ssize_t *lens, double *out,
                       const char *what)
{
    PyObject *fast = PySequence_Fast(seq, what);
    Py_ssize_t i;
    if (fast == NULL) return -1;
    if (PySequence_Fast_GET_SIZE(fast) != nparts) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd fields", what, nparts);
        Py_DECREF(fast);
        return -1;
    }
    for (i = 0; i < nparts; i++) {
        if (read_doubles(PySequence_Fast_GET_ITEM(fast, i), lens[i], out, what) < 0) {
            Py_DECREF(fast);
            return -1;
        }
        out += lens[i];
    }
    Py_DECREF(fast);
    return 0;
}

static PyObject *make_tuple(const double *v, Py_ssize_t n)
{
    PyObject *t = PyTuple_New(n);
    Py_ssize_t i;
    if (t == NULL) return NULL;
    for (i = 0; i < n; i++) {
        PyObject *f = PyFloat_FromDouble(v[i]);
        if (f == NULL) { Py_DECREF(t); return NULL; }
        PyTuple_SET_ITEM(t, i, f);
    }
    return t;
}

static const Py_ssize_t STATE_LENS[5] = {3, 3, 4, 3, 4};
static const Py_ssize_t EXT_LENS[3] = {3, 3, 3};

static PyObject *fd_step_n(PyObject *self, PyObject *args)
{
    PyObject *state, *cmd, *coeffs, *ext, *res;
    PyTypeObject *state_type;
    double dt, mu, g, x[NX], prev[NX], u[4], oc[4], c[NC + 1], e[9];
    Py_ssize_t n, k, i, off = 0;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdnOOO!dd", &state, &cmd, &dt, &n, &coeffs, &ext,
                          &PyType_Type, &state_type, &mu, &g))
        return NULL;
    if (!(dt > 0.0 && isfinite(dt))) {
        PyErr_Format(PyExc_ValueError, "dt_s must be a positive finite number of seconds");
        return NULL;
    }
    if (n < 0) {
        PyErr_Format(PyExc_ValueError, "n must be >= 0, got %zd", n);
        return NULL;
    }
    if (!PyType_IsSubtype(state_type, &PyTuple_Type)) {
        PyErr_SetString(PyExc_TypeError, "state_type must be a tuple subclass");
        return NULL;
    }
    if (read_nested(state, 5, STATE_LENS, x, "state") < 0 ||
        read_doubles(cmd, 4, u, "motor_cmd") < 0 ||
        read_doubles(coeffs, NC, c, "coeffs") < 0 ||
        read_nested(ext, 3, EXT_LENS, e, "ext") < 0)
        return NULL;
    c[NC] = g;
    for (i = 0; i < 4; i++) oc[i] = omega_cmd(u[i], c[7], c[8]);
    for (k = 0; k < n; k++) {
        memcpy(prev, x, sizeof x);
        rk4(x, oc, c, e, dt);
        normalise_and_contact(x, prev, c, e, dt, mu);
    }
    /* Build the tuple subclass directly, as tuple.__new__ does, to skip a Python-level call. */
    res = state_type->tp_alloc(state_type, 5);
    if (res == NULL) return NULL;
    for (i = 0; i < 5; i++) {
        PyObject *part = make_tuple(x + off, STATE_LENS[i]);
        if (part == NULL) { Py_DECREF(res); return NULL; }
        PyTuple_SET_ITEM(res, i, part);
        off += STATE_LENS[i];
    }
    return res;
}

static PyObject *fd_derivative(PyObject *self, PyObject *args)
{
    PyObject *xs, *ocs, *coeffs, *ext, *out;
    double x[NX], oc[4], c[NC + 1], e[9], d[NX], g;
    Py_ssize_t i;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOd", &xs, &ocs, &coeffs, &ext, &g)) return NULL;
    if (read_doubles(xs, NX, x, "x") < 0 || read_doubles(ocs, 4, oc, "omega_cmd") < 0 ||
        read_doubles(coeffs, NC, c, "coeffs") < 0 || read_doubles(ext, 9, e, "ext") < 0)
        return NULL;
    c[NC] = g;
    deriv(x, oc, c, e, d);
    out = PyList_New(NX);
    if (out == NULL) return NULL;
    for (i = 0; i < NX; i++) {
        PyObject *f = PyFloat_FromDouble(d[i]);
        if (f == NULL) { Py_DECREF(out); return NULL; }
        PyList_SET_ITEM(out, i, f);
    }
    return out;
}


static const Py_ssize_t PAYLOAD_LENS[2] = {3, 3};

static PyObject *build_record(PyTypeObject *type, const double *x, Py_ssize_t nparts,
                              const Py_ssize_t *lens)
{
    PyObject *res = type->tp_alloc(type, nparts);
    Py_ssize_t i, off = 0;
    if (res == NULL) return NULL;
    for (i = 0; i < nparts; i++) {
        PyObject *part = make_tuple(x + off, lens[i]);
        if (part == NULL) { Py_DECREF(res); return NULL; }
        PyTuple_SET_ITEM(res, i, part);
        off += lens[i];
    }
    return res;
}

static PyObject *fd_step_n_payload(PyObject *self, PyObject *args)
{
    PyObject *state, *payload, *cmd, *coeffs, *ext, *pcoeffs, *pforce, *vs, *ps, *res;
    PyTypeObject *state_type, *payload_type;
    double dt, mu, g, x[NJ], prev[NJ], u[4], oc[4], c[NC + 1], e[9], pc[NP], pf[3];
    Py_ssize_t n, k, i;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOdnOOOOO!O!dd", &state, &payload, &cmd, &dt, &n, &coeffs,
                          &ext, &pcoeffs, &pforce, &PyType_Type, &state_type, &PyType_Type,
                          &payload_type, &mu, &g))
        return NULL;
    if (!(dt > 0.0 && isfinite(dt))) {
        PyErr_Format(PyExc_ValueError, "dt_s must be a positive finite number of seconds");
        return NULL;
    }
    if (n < 0) {
        PyErr_Format(PyExc_ValueError, "n must be >= 0, got %zd", n);
        return NULL;
    }
    if (!PyType_IsSubtype(state_type, &PyTuple_Type) ||
        !PyType_IsSubtype(payload_type, &PyTuple_Type)) {
        PyErr_SetString(PyExc_TypeError, "state_type and payload_type must be tuple subclasses");
        return NULL;
    }
    if (read_nested(state, 5, STATE_LENS, x, "state") < 0 ||
        read_nested(payload, 2, PAYLOAD_LENS, x + NX, "payload") < 0 ||
        read_doubles(cmd, 4, u, "motor_cmd") < 0 ||
        read_doubles(coeffs, NC, c, "coeffs") < 0 ||
        read_nested(ext, 3, EXT_LENS, e, "ext") < 0 ||
        read_doubles(pcoeffs, NP, pc, "pcoeffs") < 0 ||
        read_doubles(pforce, 3, pf, "pforce") < 0)
        return NULL;
    c[NC] = g;
    for (i = 0; i < 4; i++) oc[i] = omega_cmd(u[i], c[7], c[8]);
    for (k = 0; k < n; k++) {
        memcpy(prev, x, sizeof x);
        rk4_joint(x, oc, c, e, pc, pf, dt);
        joint_contacts(x, prev, c, e, pc, pf, dt, mu);
    }
    vs = build_record(state_type, x, 5, STATE_LENS);
    if (vs == NULL) return NULL;
    ps = build_record(payload_type, x + NX, 2, PAYLOAD_LENS);
    if (ps == NULL) { Py_DECREF(vs); return NULL; }
    res = PyTuple_New(2);
    if (res == NULL) { Py_DECREF(vs); Py_DECREF(ps); return NULL; }
    PyTuple_SET_ITEM(res, 0, vs);
    PyTuple_SET_ITEM(res, 1, ps);
    return res;
}

static PyObject *fd_derivative_payload(PyObject *self, PyObject *args)
{
    PyObject *xs, *ocs, *coeffs, *ext, *pcoeffs, *pforce, *out;
    double x[NJ], oc[4], c[NC + 1], e[9], pc[NP], pf[3], d[NJ], g;
    Py_ssize_t i;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOOOOOd", &xs, &ocs, &coeffs, &ext, &pcoeffs, &pforce, &g))
        return NULL;
    if (read_doubles(xs, NJ, x, "x") < 0 || read_doubles(ocs, 4, oc, "omega_cmd") < 0 ||
        read_doubles(coeffs, NC, c, "coeffs") < 0 || read_doubles(ext, 9, e, "ext") < 0 ||
        read_doubles(pcoeffs, NP, pc, "pcoeffs") < 0 || read_doubles(pforce, 3, pf, "pforce") < 0)
        return NULL;
    c[NC] = g;
    joint_deriv(x, oc, c, e, pc, pf, d);
    out = PyList_New(NJ);
    if (out == NULL) return NULL;
    for (i = 0; i < NJ; i++) {
        PyObject *f = PyFloat_FromDouble(d[i]);
        if (f == NULL) { Py_DECREF(out); return NULL; }
        PyList_SET_ITEM(out, i, f);
    }
    return out;
}

static PyMethodDef fd_methods[] = {
    {"step_n", fd_step_n, METH_VARARGS,
     "step_n(state, motor_cmd, dt_s, n, coeffs, ext, state_type, mu_ground, g) -> state"},
    {"derivative", fd_derivative, METH_VARARGS,
     "derivative(x17, omega_cmd4, coeffs31, ext9, g) -> list of 17 floats"},
    {"step_n_payload", fd_step_n_payload, METH_VARARGS,
     "step_n_payload(state, payload, motor_cmd, dt_s, n, coeffs, ext, pcoeffs, pforce, "
     "state_type, payload_type, mu_ground, g) -> (state, payload)"},
    {"derivative_payload", fd_derivative_payload, METH_VARARGS,
     "derivative_payload(x23, omega_cmd4, coeffs31, ext9, pcoeffs8, pforce3, g) -> list of 23"},
    {NULL, NULL, 0, NULL}
};

static struct PyModuleDef fd_module = {
    PyModuleDef_HEAD_INIT, "_fastdyn",
    "C accelerator of sitl_plant.physics.dynamics (same model, same arithmetic).", -1,
    fd_methods, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit__fastdyn(void)
{
    return PyModule_Create(&fd_module);
}
