/* C accelerator of the onboard cascade's 250 Hz tick: attitude law (attitude.py), rate PID
 * (rate.py), mixer (mixer.py) and the finite/clamp guards of cascade.py, operation for
 * operation, so that it agrees with the pure-Python reference to rounding.  The laws, their
 * sources (PX4 AttitudeControl, rate_control, ControlAllocationSequentialDesaturation) and the
 * units are documented in those Python modules; this file only repeats their arithmetic.
 *
 * The state and the gains stay in the Python objects: Tick(att_gains, rate_gains, rate_state,
 * mixer_pack, out) keeps buffer views of five array('d') the Python classes own and rewrite in
 * place (AttitudeController._pack, RateController._gpack / _state, Mixer._pack, Cascade._out),
 * so reset(), set_gains(), set_saturation() and the integrator read-outs see one state whatever
 * backend ran the last tick.  Layouts (indices) are the *_LEN / offsets below and the matching
 * constants in the Python modules.
 *
 * Tick.attitude(q_sp, thrust, yaw_ff, q, omega, dt, landed) -> safe motor command (4-tuple)
 * Tick.rates(rates_sp, thrust, omega, dt, landed)           -> safe motor command (4-tuple)
 *
 * Floating-point contraction (FMA) is disabled so the arithmetic matches Python's.
 */
#include "../../_accel.h"   /* CPython, libm, FMA off, read_doubles */

/* attitude pack: kp[3], yaw_weight, rate_max[3] */
#define ATT_LEN 7
/* rate gains: p[3], i[3], d[3], ff[3], int_lim[3], dgyro_cutoff_hz, i_factor_rad_s */
#define RG_LEN 17
/* rate state: integ[3], accel[3], prev_rate[3], has_prev, sat_pos[3], sat_neg[3] */
#define RS_LEN 16
/* mixer pack: cols[4][4] (roll, pitch, yaw, thrust) x rotor, e[4][4] rows x rotor, idle */
#define MX_LEN 33
/* out: thrust, rates_sp[3], torque[3], mixer cmd[4], sat_pos[3], sat_neg[3], alloc[3],
 * alloc_thrust */
#define OUT_LEN 21

#define MIN_YAW_MARGIN 0.15
#define WEAK_EFF 0.2
#define SAT_EPS 1e-6

typedef struct {
    PyObject_HEAD
    Py_buffer b[5];
    int nb;
    const double *att, *rg, *mx;
    double *rs, *out;
} TickObject;

static int fin(double v) { return v - v == 0.0; }          /* Python's `v - v == 0.0` */
static double finite_or(double v, double f) { return fin(v) ? v : f; }
static double py_max(double a, double b) { return b > a ? b : a; }   /* max(a, b) */
static double py_min(double a, double b) { return b < a ? b : a; }   /* min(a, b) */

/* ---- quaternion helpers (quat.py) ---------------------------------------------------- */

static void q_normalize(const double *q, double *o)
{
    const double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double inv;
    if (!(n > 1e-12) || n == HUGE_VAL) {
        o[0] = 1.0; o[1] = 0.0; o[2] = 0.0; o[3] = 0.0;
        return;
    }
    inv = 1.0 / n;
    o[0] = q[0] * inv; o[1] = q[1] * inv; o[2] = q[2] * inv; o[3] = q[3] * inv;
}

static void q_mul(const double *a, const double *b, double *o)
{
    const double aw = a[0], ax = a[1], ay = a[2], az = a[3];
    const double bw = b[0], bx = b[1], by = b[2], bz = b[3];
    o[0] = aw * bw - ax * bx - ay * by - az * bz;
    o[1] = aw * bx + ax * bw + ay * bz - az * by;
    o[2] = aw * by - ax * bz + ay * bw + az * bx;
    o[3] = aw * bz + ax * by - ay * bx + az * bw;
}

static void q_conj(const double *q, double *o)
{
    o[0] = q[0]; o[1] = -q[1]; o[2] = -q[2]; o[3] = -q[3];
}

static void q_canonical(double *q)
{
    if (q[0] < 0.0 || (q[0] == 0.0 && (q[1] < 0.0 || (q[1] == 0.0 && (
            q[2] < 0.0 || (q[2] == 0.0 && q[3] < 0.0)))))) {
        q[0] = -q[0]; q[1] = -q[1]; q[2] = -q[2]; q[3] = -q[3];
    }
}

static void dcm_z(const double *q, double *o)
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    o[0] = 2.0 * (x * z + w * y);
    o[1] = 2.0 * (y * z - w * x);
    o[2] = 1.0 - 2.0 * (x * x + y * y);
}

static void q_from_two_vectors(const double *s, const double *d, double *o)
{
    const double sx = s[0], sy = s[1], sz = s[2], dx = d[0], dy = d[1], dz = d[2];
    const double cx = sy * dz - sz * dy, cy = sz * dx - sx * dz, cz = sx * dy - sy * dx;
    const double dot = sx * dx + sy * dy + sz * dz;
    double t[4];
    if (sqrt(cx * cx + cy * cy + cz * cz) < 1e-5 && dot < 0.0) {
        const double ax = fabs(sx), ay = fabs(sy), az = fabs(sz);
        t[0] = 0.0;
        if (ax < ay) {
            if (ax < az) { t[1] = 0.0; t[2] = sz; t[3] = -sy; }
            else { t[1] = sy; t[2] = -sx; t[3] = 0.0; }
        } else {
            if (ay < az) { t[1] = -sz; t[2] = 0.0; t[3] = sx; }
            else { t[1] = sy; t[2] = -sx; t[3] = 0.0; }
        }
        q_normalize(t, o);
        return;
    }
    t[0] = dot + sqrt((sx * sx + sy * sy + sz * sz) * (dx * dx + dy * dy + dz * dz));
    t[1] = cx; t[2] = cy; t[3] = cz;
    q_normalize(t, o);
}

/* ---- the laws ----------------------------------------------------------------------- */

static double clamp_sym(double v, double l)
{
    return v > l ? l : (v < -l ? -l : v);
}

/* AttitudeController.update */
static void attitude(const double *g, const double *q_sp_in, const double *q_in, double ff,
                     double *rates)
{
    double q[4], qd[4], ez[3], ezd[3], qr[4], t[4], qc[4], qdy[4], qdw[4], qe[4];
    double cw, sz, w, rx, ry, rz;
    q_normalize(q_in, q);
    q_normalize(q_sp_in, qd);
    dcm_z(q, ez);
    dcm_z(qd, ezd);
    q_from_two_vectors(ez, ezd, t);
    if (fabs(t[1]) > 1.0 - 1e-5 || fabs(t[2]) > 1.0 - 1e-5) {
        qr[0] = qd[0]; qr[1] = qd[1]; qr[2] = qd[2]; qr[3] = qd[3];
    } else {
        q_mul(t, q, qr);
    }
    q_conj(qr, qc);
    q_mul(qc, qd, qdy);
    q_canonical(qdy);
    cw = py_min(1.0, py_max(-1.0, qdy[0]));
    sz = py_min(1.0, py_max(-1.0, qdy[3]));
    w = g[3];
    t[0] = cos(w * acos(cw)); t[1] = 0.0; t[2] = 0.0; t[3] = sin(w * asin(sz));
    q_mul(qr, t, qdw);
    q_conj(q, qc);
    q_mul(qc, qdw, qe);
    q_canonical(qe);
    rx = 2.0 * qe[1] * g[0];
    ry = 2.0 * qe[2] * g[1];
    rz = 2.0 * qe[3] * g[2];
    if (ff == ff && isfinite(ff)) {
        const double qw = q[0], qx = q[1], qy = q[2], qz = q[3];
        rx += 2.0 * (qx * qz - qw * qy) * ff;
        ry += 2.0 * (qy * qz + qw * qx) * ff;
        rz += (1.0 - 2.0 * (qx * qx + qy * qy)) * ff;
    }
    rates[0] = clamp_sym(rx, g[4]);
    rates[1] = clamp_sym(ry, g[5]);
    rates[2] = clamp_sym(rz, g[6]);
}

/* RateController.update (state updated in place) */
static void rate(const double *g, double *s, const double *sp, const double *r, double dt,
                 int landed, double *out)
{
    const double *prev;
    double alpha, inv_dt, fc = g[15];
    int i;
    if (s[9] == 0.0 || dt <= 0.0) {
        s[6] = r[0]; s[7] = r[1]; s[8] = r[2]; s[9] = 1.0;
    }
    prev = s + 6;
    alpha = (fc <= 0.0 || dt <= 0.0) ? 1.0 : 1.0 - exp(-2.0 * M_PI * fc * dt);
    inv_dt = dt > 0.0 ? 1.0 / dt : 0.0;
    for (i = 0; i < 3; i++) {
        const double raw = (r[i] - prev[i]) * inv_dt;
        double err, u;
        if (raw == raw) s[3 + i] += alpha * (raw - s[3 + i]);
        err = sp[i] - r[i];
        u = g[i] * err + s[i] - g[6 + i] * s[3 + i] + g[9 + i] * sp[i];
        out[i] = (u != u) ? u : (u > 1.0 ? 1.0 : (u < -1.0 ? -1.0 : u));
        if (!landed) {
            double f;
            if (s[10 + i] != 0.0 && err > 0.0) err = 0.0;
            if (s[13 + i] != 0.0 && err < 0.0) err = 0.0;
            f = err / g[16];
            f = 1.0 - f * f;
            if (f > 0.0) {
                const double nxt = s[i] + f * g[3 + i] * err * dt;
                if (isfinite(nxt)) s[i] = clamp_sym(nxt, g[12 + i]);
            }
        }
    }
    s[6] = r[0]; s[7] = r[1]; s[8] = r[2];
}

static int inside(const double *u, double lo, double hi)
{
    return lo <= u[0] && u[0] <= hi && lo <= u[1] && u[1] <= hi && lo <= u[2] && u[2] <= hi
        && lo <= u[3] && u[3] <= hi;
}

static double des_gain(const double *v, const double *u, double lo, double hi)
{
    double k_min = 0.0, k_max = 0.0, k;
    int j;
    for (j = 0; j < 4; j++) {
        const double vj = v[j], uj = u[j];
        if (-WEAK_EFF < vj && vj < WEAK_EFF) continue;
        if (uj < lo) {
            k = (lo - uj) / vj;
            k_min = k < k_min ? k : k_min;
            k_max = k > k_max ? k : k_max;
        }
        if (uj > hi) {
            k = (hi - uj) / vj;
            k_min = k < k_min ? k : k_min;
            k_max = k > k_max ? k : k_max;
        }
    }
    return k_min + k_max;
}

static void desaturate(double *u, const double *v, double lo, double hi, double k_lo,
                       double k_hi)
{
    double u1[4], k = des_gain(v, u, lo, hi);
    int j;
    for (j = 0; j < 4; j++) u1[j] = u[j] + k * v[j];
    k += 0.5 * des_gain(v, u1, lo, hi);
    k = k < k_lo ? k_lo : (k > k_hi ? k_hi : k);
    for (j = 0; j < 4; j++) u[j] += k * v[j];
}

/* Mixer.mix; o: cmd[4], sat_pos[3], sat_neg[3], alloc[3], alloc_thrust (the out layout) */
static void mix(const double *m, double thrust, const double *tq, double *o)
{
    const double *cr = m, *cp = m + 4, *cy = m + 8, *ct = m + 12, *e = m + 16;
    const double lo = m[32], hi = 1.0;
    const double inf = HUGE_VAL;
    double t = fin(thrust) ? thrust : 0.0;
    const double r = finite_or(tq[0], 0.0), p = finite_or(tq[1], 0.0), y = finite_or(tq[2], 0.0);
    double u[4], a[4];
    int j, k;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    for (j = 0; j < 4; j++) u[j] = ct[j] * t + cr[j] * r + cp[j] * p;
    if (!inside(u, lo, hi)) {
        desaturate(u, ct, lo, hi, -inf, 0.0);
        desaturate(u, cr, lo, hi, -inf, inf);
        desaturate(u, cp, lo, hi, -inf, inf);
    }
    for (j = 0; j < 4; j++) u[j] += cy[j] * y;
    if (!inside(u, lo, hi)) {
        desaturate(u, cy, lo, hi + (hi - lo) * MIN_YAW_MARGIN, -inf, inf);
        desaturate(u, ct, lo, hi, -inf, 0.0);
    }
    for (j = 0; j < 4; j++) u[j] = u[j] < lo ? lo : (u[j] > hi ? hi : u[j]);
    for (k = 0; k < 4; k++)
        a[k] = e[4 * k] * u[0] + e[4 * k + 1] * u[1] + e[4 * k + 2] * u[2] + e[4 * k + 3] * u[3];
    for (j = 0; j < 4; j++) o[j] = u[j];
    o[4] = r - a[0] > SAT_EPS; o[5] = p - a[1] > SAT_EPS; o[6] = y - a[2] > SAT_EPS;
    o[7] = r - a[0] < -SAT_EPS; o[8] = p - a[1] < -SAT_EPS; o[9] = y - a[2] < -SAT_EPS;
    o[10] = a[0]; o[11] = a[1]; o[12] = a[2]; o[13] = a[3];
}

/* Cascade._rates after the rate setpoint: guards, rate PID, mixer, saturation feedback. */
static PyObject *rates_tail(TickObject *self, const double *rates_sp_in, double thrust_in,
                            const double *omega, double dt, int landed)
{
    double *o = self->out, *s = self->rs, tq[3];
    const double idle = self->mx[32];
    PyObject *res;
    int i;
    for (i = 0; i < 3; i++) o[1 + i] = finite_or(rates_sp_in[i], 0.0);
    rate(self->rg, s, o + 1, omega, dt, landed, tq);
    for (i = 0; i < 3; i++) o[4 + i] = finite_or(tq[i], 0.0);
    o[0] = py_min(1.0, py_max(0.0, finite_or(thrust_in, 0.0)));
    mix(self->mx, o[0], o + 4, o + 7);
    for (i = 0; i < 6; i++) s[10 + i] = o[11 + i];
    res = PyTuple_New(4);
    if (res == NULL) return NULL;
    for (i = 0; i < 4; i++) {   /* cascade._safe */
        const double c = o[7 + i];
        const double v = !fin(c) ? idle : (c < 0.0 ? 0.0 : (c > 1.0 ? 1.0 : c));
        PyObject *f = PyFloat_FromDouble(v);
        if (f == NULL) { Py_DECREF(res); return NULL; }
        PyTuple_SET_ITEM(res, i, f);
    }
    return res;
}

/* ---- argument reading ----------------------------------------------------------------- */

static int read_num(PyObject *v, double *out)
{
    *out = PyFloat_CheckExact(v) ? PyFloat_AS_DOUBLE(v) : PyFloat_AsDouble(v);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

static PyObject *tick_attitude(TickObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double q_sp[4], q[4], omega[3], rsp[3], thrust, ff, dt;
    int landed;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError,
                        "attitude(q_sp, thrust, yaw_ff, q, omega, dt, landed) takes 7 arguments");
        return NULL;
    }
    if (read_doubles(args[0], 4, q_sp, "q_sp") < 0 || read_num(args[1], &thrust) < 0 ||
        read_num(args[2], &ff) < 0 || read_doubles(args[3], 4, q, "q") < 0 ||
        read_doubles(args[4], 3, omega, "omega") < 0 || read_num(args[5], &dt) < 0)
        return NULL;
    if ((landed = PyObject_IsTrue(args[6])) < 0) return NULL;
    attitude(self->att, q_sp, q, ff, rsp);
    return rates_tail(self, rsp, thrust, omega, dt, landed);
}

static PyObject *tick_rates(TickObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double rsp[3], omega[3], thrust, dt;
    int landed;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError,
                        "rates(rates_sp, thrust, omega, dt, landed) takes 5 arguments");
        return NULL;
    }
    if (read_doubles(args[0], 3, rsp, "rates_sp") < 0 || read_num(args[1], &thrust) < 0 ||
        read_doubles(args[2], 3, omega, "omega") < 0 || read_num(args[3], &dt) < 0)
        return NULL;
    if ((landed = PyObject_IsTrue(args[4])) < 0) return NULL;
    return rates_tail(self, rsp, thrust, omega, dt, landed);
}

/* ---- the type ------------------------------------------------------------------------- */

static void tick_dealloc(TickObject *self)
{
    int i;
    for (i = 0; i < self->nb; i++) PyBuffer_Release(&self->b[i]);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int tick_init(TickObject *self, PyObject *args, PyObject *kw)
{
    static const Py_ssize_t lens[5] = {ATT_LEN, RG_LEN, RS_LEN, MX_LEN, OUT_LEN};
    static const char *names[5] = {"att_gains", "rate_gains", "rate_state", "mixer", "out"};
    PyObject *objs[5];
    int i;
    (void)kw;
    if (self->nb) {
        PyErr_SetString(PyExc_RuntimeError, "Tick is already initialised");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "OOOOO", &objs[0], &objs[1], &objs[2], &objs[3], &objs[4]))
        return -1;
    for (i = 0; i < 5; i++) {
        Py_buffer *b = &self->b[i];
        if (PyObject_GetBuffer(objs[i], b, PyBUF_WRITABLE | PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0)
            return -1;
        self->nb = i + 1;
        if (b->itemsize != sizeof(double) || b->format == NULL || strcmp(b->format, "d") != 0
                || b->len != lens[i] * (Py_ssize_t)sizeof(double)) {
            PyErr_Format(PyExc_ValueError, "%s: expected a writable buffer of %zd doubles",
                         names[i], lens[i]);
            return -1;
        }
    }
    self->att = self->b[0].buf;
    self->rg = self->b[1].buf;
    self->rs = self->b[2].buf;
    self->mx = self->b[3].buf;
    self->out = self->b[4].buf;
    return 0;
}

static PyMethodDef tick_methods[] = {
    {"attitude", (PyCFunction)(void (*)(void))tick_attitude, METH_FASTCALL,
     "attitude(q_sp, thrust, yaw_ff, q, omega, dt, landed) -> motor command (4-tuple)"},
    {"rates", (PyCFunction)(void (*)(void))tick_rates, METH_FASTCALL,
     "rates(rates_sp, thrust, omega, dt, landed) -> motor command (4-tuple)"},
    {NULL, NULL, 0, NULL}
};

static PyTypeObject TickType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "sitl_plant.firmware.control._fastctl.Tick",
    .tp_basicsize = sizeof(TickObject),
    .tp_dealloc = (destructor)tick_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Tick(att_gains, rate_gains, rate_state, mixer, out): the cascade tick on "
              "buffers owned by the Python controllers.",
    .tp_methods = tick_methods,
    .tp_init = (initproc)tick_init,
    .tp_new = PyType_GenericNew,
};

static struct PyModuleDef fc_module = {
    PyModuleDef_HEAD_INIT, "_fastctl",
    "C accelerator of the onboard cascade tick (same laws, same arithmetic).", -1,
    NULL, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit__fastctl(void)
{
    PyObject *m;
    if (PyType_Ready(&TickType) < 0) return NULL;
    m = PyModule_Create(&fc_module);
    if (m == NULL) return NULL;
    Py_INCREF(&TickType);
    if (PyModule_AddObject(m, "Tick", (PyObject *)&TickType) < 0) {
        Py_DECREF(&TickType);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddIntConstant(m, "OUT_LEN", OUT_LEN) < 0) { Py_DECREF(m); return NULL; }
    return m;
}
