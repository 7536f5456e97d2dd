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
 *
 * Only the CPython C API and libm are used.  Floating-point contraction (FMA) is disabled so
 * the arithmetic matches Python's, which never fuses.
 */
#include "../_accel.h"   /* CPython, libm, FMA off, read_doubles */

#define NX 17
#define NC 31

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

static PyMethodDef fd_methods[] = {
    {"step_n", fd_step_n, METH_VARARGS,
     "step_n(state, motor_cmd, dt_s, n, coeffs, ext, state_type, mu_ground, g) -> state"},
    {"derivative", fd_derivative, METH_VARARGS,
     "derivative(x17, omega_cmd4, coeffs31, ext9, g) -> list of 17 floats"},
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
