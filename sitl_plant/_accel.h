/* What the C accelerators share (physics/_fastdyn.c, firmware/control/_fastctl.c): the
 * CPython headers, floating-point contraction (FMA) off so the arithmetic matches Python's,
 * which never fuses, and reading a sequence of n floats. Included by each extension's single
 * source file, so the helpers are static there. */
#ifndef SITL_ACCEL_H
#define SITL_ACCEL_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("fp-contract=off")
#endif
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

/* n floats from seq into out (a tuple of floats without a copy); -1 with an exception set if
 * seq is not a sequence of n numbers ("what" names it in the message). */
static int read_doubles(PyObject *seq, Py_ssize_t n, double *out, const char *what)
{
    PyObject *fast;
    Py_ssize_t i;
    if (PyTuple_CheckExact(seq) && PyTuple_GET_SIZE(seq) == n) {
        for (i = 0; i < n; i++) {
            PyObject *it = PyTuple_GET_ITEM(seq, i);
            out[i] = PyFloat_CheckExact(it) ? PyFloat_AS_DOUBLE(it) : PyFloat_AsDouble(it);
            if (out[i] == -1.0 && PyErr_Occurred()) return -1;
        }
        return 0;
    }
    fast = PySequence_Fast(seq, what);
    if (fast == NULL) return -1;
    if (PySequence_Fast_GET_SIZE(fast) != n) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd values, got %zd", what, n,
                     PySequence_Fast_GET_SIZE(fast));
        Py_DECREF(fast);
        return -1;
    }
    for (i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
        if (out[i] == -1.0 && PyErr_Occurred()) { Py_DECREF(fast); return -1; }
    }
    Py_DECREF(fast);
    return 0;
}

#endif
