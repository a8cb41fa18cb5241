/* ospace_lib._speedups: two inner loops of the pair detector in C, optional.
 *
 * Both compute exactly what their Python/numpy versions compute, bit for bit; the
 * package falls back to those when this module is not built (see ospace_lib/_compiled.py,
 * and tests/test_speedups.py, which holds the two to each other).
 *
 *   expand(cost, h, init, lab_out, held_out, max_cycles)
 *       GCFF's alpha-expansion with label cost h and no pairwise terms
 *       (ospace_lib.baselines.gcff._expand): cost is (L, n) doubles, row l the cost of
 *       every person under label l; init the starting labels (int64, n).
 *   expand_batch(cost, cost_offset, n_labels, n_people, h, member_offset, seg, held, k_out,
 *                changed_out, max_cycles)
 *       one such solve of each of many problems (a round of GCFF's loop over the
 *       neighbourhoods, ospace_lib.baselines.gcff._run_problems_c), each problem's labels
 *       then renumbered 0..k-1 in order of the old numbers and its held costs maxed in place.
 *   forest_leaves(X, feature, threshold, left, right, roots, max_depth, out)
 *       the leaf each row of X (n, F) reaches in each tree (out: int64, n x trees),
 *       x <= threshold going left, a leaf pointing to itself
 *       (ospace_lib.beyond.affinity._Forest.leaves).
 *
 * Floating point: only additions, subtractions and comparisons of doubles, in the order
 * the Python code makes them (Python's sum() of floats on 3.10 and 3.11 adds left to right
 * from 0, as here). Build without -ffast-math and without FMA contraction
 * (-ffp-contract=off, set in pyproject.toml).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static int get_buffer(PyObject *obj, Py_buffer *view, int writable, const char *fmt, Py_ssize_t itemsize,
                      const char *name) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0)
        return -1;
    if (view->itemsize != itemsize || view->format == NULL || strchr(fmt, view->format[0]) == NULL ||
        view->format[1] != '\0') {
        PyErr_Format(PyExc_TypeError, "%s: expected a contiguous buffer of %s", name,
                     itemsize == 8 && fmt[0] == 'd' ? "float64" : "int64");
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ alpha-expansion */

static int run_expand(const double *C, Py_ssize_t L, Py_ssize_t n, double h, const int64_t *init,
                      int64_t *lab, double *held, long max_cycles) {
    double *cur = malloc(sizeof(double) * (n ? n : 1));
    double *delta = malloc(sizeof(double) * (n ? n : 1));
    double *sum_all = malloc(sizeof(double) * L);
    double *sum_neg = malloc(sizeof(double) * L);
    double *min_d = malloc(sizeof(double) * L);
    double *max_d = malloc(sizeof(double) * L);
    Py_ssize_t *cnt = malloc(sizeof(Py_ssize_t) * L);
    Py_ssize_t *cnt_neg = malloc(sizeof(Py_ssize_t) * L);
    Py_ssize_t *arg_max = malloc(sizeof(Py_ssize_t) * L);
    Py_ssize_t *members = malloc(sizeof(Py_ssize_t) * L); /* current size of each label */
    char *near = malloc(L ? L : 1);
    char *mode = malloc(L ? L : 1); /* 0: stays, 1: moves wholly, 2: its negative deltas move */
    int ok = cur && delta && sum_all && sum_neg && min_d && max_d && cnt && cnt_neg && arg_max && members &&
             near && mode;
    if (ok) {
        const double tol = 1e-9 * h;
        for (Py_ssize_t l = 0; l < L; l++)
            members[l] = 0;
        for (Py_ssize_t i = 0; i < n; i++) {
            lab[i] = init[i];
            cur[i] = C[lab[i] * n + i];
            held[i] = cur[i];
            members[lab[i]]++;
        }
        for (long cycle = 0; cycle < max_cycles; cycle++) {
            int moved = 0;
            for (Py_ssize_t a = 0; a < L; a++) {
                const double *Ca = C + a * n;
                double total = members[a] ? 0.0 : h;
                int any_switch = 0;
                for (Py_ssize_t l = 0; l < L; l++) {
                    near[l] = 0;
                    cnt[l] = 0;
                    cnt_neg[l] = 0;
                    sum_all[l] = 0.0;
                    sum_neg[l] = 0.0;
                    mode[l] = 0;
                }
                /* each label's members in ascending order: their deltas summed as Python
                   sums the list (left to right from 0), the first largest delta kept */
                for (Py_ssize_t i = 0; i < n; i++) {
                    Py_ssize_t l = lab[i];
                    double d = Ca[i] - cur[i];
                    delta[i] = d;
                    if (d < h)
                        near[l] = 1;
                    if (cnt[l] == 0) {
                        min_d[l] = d;
                        max_d[l] = d;
                        arg_max[l] = i;
                    } else {
                        if (d < min_d[l])
                            min_d[l] = d;
                        if (d > max_d[l]) {
                            max_d[l] = d;
                            arg_max[l] = i;
                        }
                    }
                    cnt[l]++;
                    sum_all[l] = sum_all[l] + d;
                    if (d < 0) {
                        sum_neg[l] = sum_neg[l] + d;
                        cnt_neg[l]++;
                    }
                }
                for (Py_ssize_t l = 0; l < L; l++) {
                    if (!near[l] || l == a || cnt[l] == 0)
                        continue;
                    if (cnt[l] == 1) {
                        double dl = sum_all[l] - h; /* the one member's delta, less h */
                        if (dl < 0) {
                            total += dl;
                            mode[l] = 1;
                            any_switch = 1;
                        }
                        continue;
                    }
                    double all_in = sum_all[l] - h;
                    if (min_d[l] >= 0) {
                        if (all_in < 0) {
                            total += all_in;
                            mode[l] = 1;
                            any_switch = 1;
                        }
                        continue;
                    }
                    double some_in = sum_neg[l];
                    int drop_max = cnt_neg[l] == cnt[l]; /* one member must stay: the one losing least */
                    if (drop_max)
                        some_in -= max_d[l];
                    if (all_in < some_in) {
                        total += all_in;
                        mode[l] = 1;
                        any_switch = 1;
                    } else {
                        total += some_in;
                        mode[l] = drop_max ? 3 : 2;
                        if (cnt_neg[l] - (drop_max ? 1 : 0) > 0)
                            any_switch = 1;
                    }
                }
                if (any_switch && total < -tol) {
                    for (Py_ssize_t i = 0; i < n; i++) {
                        Py_ssize_t l = lab[i];
                        int go = mode[l] == 1 || (mode[l] >= 2 && delta[i] < 0 && !(mode[l] == 3 && i == arg_max[l]));
                        if (!go)
                            continue;
                        members[l]--;
                        members[a]++;
                        lab[i] = a;
                        cur[i] = Ca[i];
                        if (Ca[i] > held[i])
                            held[i] = Ca[i];
                    }
                    moved = 1;
                }
            }
            if (!moved)
                break;
        }
    }
    free(cur);
    free(delta);
    free(sum_all);
    free(sum_neg);
    free(min_d);
    free(max_d);
    free(cnt);
    free(cnt_neg);
    free(arg_max);
    free(members);
    free(near);
    free(mode);
    return ok ? 0 : -1;
}

static PyObject *py_expand(PyObject *self, PyObject *args) {
    PyObject *o_cost, *o_init, *o_lab, *o_held;
    double h;
    long max_cycles;
    if (!PyArg_ParseTuple(args, "OdOOOl", &o_cost, &h, &o_init, &o_lab, &o_held, &max_cycles))
        return NULL;
    Py_buffer cost, init, lab, held;
    if (get_buffer(o_cost, &cost, 0, "d", 8, "cost") < 0)
        return NULL;
    if (get_buffer(o_init, &init, 0, "lq", 8, "init") < 0) {
        PyBuffer_Release(&cost);
        return NULL;
    }
    if (get_buffer(o_lab, &lab, 1, "lq", 8, "lab_out") < 0) {
        PyBuffer_Release(&cost);
        PyBuffer_Release(&init);
        return NULL;
    }
    if (get_buffer(o_held, &held, 1, "d", 8, "held_out") < 0) {
        PyBuffer_Release(&cost);
        PyBuffer_Release(&init);
        PyBuffer_Release(&lab);
        return NULL;
    }
    Py_ssize_t n = init.len / 8, total = cost.len / 8;
    PyObject *result = NULL;
    const int64_t *ini = init.buf;
    Py_ssize_t L = n ? total / n : 0;
    int bad = lab.len / 8 != n || held.len / 8 != n || (n && total % n) || (n == 0 && total != 0);
    for (Py_ssize_t i = 0; !bad && i < n; i++)
        bad = ini[i] < 0 || ini[i] >= L;
    if (bad) {
        PyErr_SetString(PyExc_ValueError, "expand: cost must be (L, n), init, lab_out and held_out (n,), "
                                          "init in range(L)");
    } else {
        int rc;
        Py_BEGIN_ALLOW_THREADS
        rc = run_expand(cost.buf, L, n, h, ini, lab.buf, held.buf, max_cycles);
        Py_END_ALLOW_THREADS
        if (rc < 0)
            PyErr_NoMemory();
        else
            result = Py_NewRef(Py_None);
    }
    PyBuffer_Release(&cost);
    PyBuffer_Release(&init);
    PyBuffer_Release(&lab);
    PyBuffer_Release(&held);
    return result;
}

/* expand_batch: one solve of each of many problems, then each problem's labels renumbered
   0..k-1 in order of the old label numbers (what GCFF's loop does after a solve). */
static PyObject *py_expand_batch(PyObject *self, PyObject *args) {
    PyObject *objs[10];
    long max_cycles;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOl", &objs[0], &objs[1], &objs[2], &objs[3], &objs[4], &objs[5],
                          &objs[6], &objs[7], &objs[8], &objs[9], &max_cycles))
        return NULL;
    static const char *names[10] = {"cost", "cost_offset", "n_labels", "n_people", "h", "member_offset",
                                    "seg", "held", "k_out", "changed_out"};
    static const char *fmts[10] = {"d", "lq", "lq", "lq", "d", "lq", "lq", "d", "lq", "lq"};
    static const int writable[10] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1};
    Py_buffer b[10];
    int got = 0;
    PyObject *result = NULL;
    int64_t *lab = NULL, *init = NULL, *rank = NULL;
    double *held_one = NULL;
    for (; got < 10; got++)
        if (get_buffer(objs[got], &b[got], writable[got], fmts[got], 8, names[got]) < 0)
            goto done;
    {
        Py_ssize_t Q = b[1].len / 8, ncost = b[0].len / 8, nseg = b[6].len / 8;
        const double *cost = b[0].buf, *hs = b[4].buf;
        const int64_t *c_off = b[1].buf, *Ls = b[2].buf, *ns = b[3].buf, *m_off = b[5].buf;
        int64_t *seg = b[6].buf, *ks = b[8].buf, *changed = b[9].buf;
        double *held = b[7].buf;
        int bad = b[2].len / 8 != Q || b[3].len / 8 != Q || b[4].len / 8 != Q || b[5].len / 8 != Q ||
                  b[8].len / 8 != Q || b[9].len / 8 != Q || b[7].len / 8 != nseg;
        Py_ssize_t most = 1;
        for (Py_ssize_t k = 0; !bad && k < Q; k++) {
            bad = Ls[k] < 1 || ns[k] < 1 || c_off[k] < 0 || c_off[k] + Ls[k] * ns[k] > ncost || m_off[k] < 0 ||
                  m_off[k] + ns[k] > nseg;
            for (Py_ssize_t i = 0; !bad && i < ns[k]; i++)
                bad = seg[m_off[k] + i] < 0 || seg[m_off[k] + i] >= Ls[k];
            if (!bad && ns[k] > most)
                most = ns[k];
            if (!bad && Ls[k] > most)
                most = Ls[k];
        }
        if (bad) {
            PyErr_SetString(PyExc_ValueError, "expand_batch: inconsistent offsets, sizes or labels");
            goto done;
        }
        lab = malloc(sizeof(int64_t) * most);
        init = malloc(sizeof(int64_t) * most);
        rank = malloc(sizeof(int64_t) * most);
        held_one = malloc(sizeof(double) * most);
        if (!lab || !init || !rank || !held_one) {
            PyErr_NoMemory();
            goto done;
        }
        int rc = 0;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < Q && rc == 0; k++) {
            Py_ssize_t n = ns[k], L = Ls[k];
            int64_t *sg = seg + m_off[k];
            double *hd = held + m_off[k];
            memcpy(init, sg, sizeof(int64_t) * n);
            rc = run_expand(cost + c_off[k], L, n, hs[k], init, lab, held_one, max_cycles);
            if (rc)
                break;
            for (Py_ssize_t l = 0; l < L; l++)
                rank[l] = -1;
            for (Py_ssize_t i = 0; i < n; i++)
                rank[lab[i]] = 0;
            int64_t next = 0;
            for (Py_ssize_t l = 0; l < L; l++)
                if (rank[l] == 0)
                    rank[l] = ++next; /* 1-based while marking */
            int ch = 0;
            for (Py_ssize_t i = 0; i < n; i++) {
                int64_t v = rank[lab[i]] - 1;
                ch |= v != sg[i];
                sg[i] = v;
                if (held_one[i] > hd[i])
                    hd[i] = held_one[i];
            }
            ks[k] = next;
            changed[k] = ch;
        }
        Py_END_ALLOW_THREADS
        if (rc)
            PyErr_NoMemory();
        else
            result = Py_NewRef(Py_None);
    }
done:
    free(lab);
    free(init);
    free(rank);
    free(held_one);
    for (int k = 0; k < got; k++)
        PyBuffer_Release(&b[k]);
    return result;
}

/* ------------------------------------------------------------------ the trees */

static PyObject *py_forest_leaves(PyObject *self, PyObject *args) {
    PyObject *objs[7];
    long max_depth;
    if (!PyArg_ParseTuple(args, "OOOOOOlO", &objs[0], &objs[1], &objs[2], &objs[3], &objs[4], &objs[5],
                          &max_depth, &objs[6]))
        return NULL;
    static const char *names[7] = {"X", "feature", "threshold", "left", "right", "roots", "out"};
    static const char *fmts[7] = {"d", "lq", "d", "lq", "lq", "lq", "lq"};
    Py_buffer b[7];
    int got = 0;
    PyObject *result = NULL;
    for (; got < 7; got++)
        if (get_buffer(objs[got], &b[got], got == 6, fmts[got], 8, names[got]) < 0)
            goto done;
    {
        Py_ssize_t nodes = b[1].len / 8, trees = b[5].len / 8, F;
        Py_ssize_t rows;
        if (b[0].ndim != 2) {
            PyErr_SetString(PyExc_ValueError, "forest_leaves: X must be 2-D");
            goto done;
        }
        rows = b[0].shape[0];
        F = b[0].shape[1];
        const double *X = b[0].buf, *thr = b[2].buf;
        const int64_t *feat = b[1].buf, *left = b[3].buf, *right = b[4].buf, *roots = b[5].buf;
        int64_t *out = b[6].buf;
        int bad = b[2].len / 8 != nodes || b[3].len / 8 != nodes || b[4].len / 8 != nodes ||
                  b[6].len / 8 != rows * trees || max_depth < 0;
        for (Py_ssize_t k = 0; !bad && k < nodes; k++)
            bad = feat[k] < 0 || feat[k] >= F || left[k] < 0 || left[k] >= nodes || right[k] < 0 ||
                  right[k] >= nodes;
        for (Py_ssize_t t = 0; !bad && t < trees; t++)
            bad = roots[t] < 0 || roots[t] >= nodes;
        if (bad) {
            PyErr_SetString(PyExc_ValueError, "forest_leaves: inconsistent tree arrays or output shape");
            goto done;
        }
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t r = 0; r < rows; r++) {
            const double *x = X + r * F;
            int64_t *o = out + r * trees;
            for (Py_ssize_t t = 0; t < trees; t++) {
                int64_t node = roots[t];
                /* at most max_depth steps, as the numpy walk takes */
                for (long d = 0; d < max_depth && left[node] != node; d++)
                    node = x[feat[node]] > thr[node] ? right[node] : left[node];
                o[t] = node;
            }
        }
        Py_END_ALLOW_THREADS
        result = Py_NewRef(Py_None);
    }
done:
    for (int k = 0; k < got; k++)
        PyBuffer_Release(&b[k]);
    return result;
}

static PyMethodDef methods[] = {
    {"expand", py_expand, METH_VARARGS,
     "expand(cost, h, init, lab_out, held_out, max_cycles): GCFF's alpha-expansion, in place."},
    {"expand_batch", py_expand_batch, METH_VARARGS,
     "expand_batch(cost, cost_offset, n_labels, n_people, h, member_offset, seg, held, k_out, changed_out, "
     "max_cycles): one solve of each problem, labels renumbered, held costs maxed, in place."},
    {"forest_leaves", py_forest_leaves, METH_VARARGS,
     "forest_leaves(X, feature, threshold, left, right, roots, max_depth, out): each row's leaf in each tree."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_speedups",
                                    "Inner loops of GCFF and the pair detector's trees in C (optional).", -1,
                                    methods};

PyMODINIT_FUNC PyInit__speedups(void) { return PyModule_Create(&module); }
