/* climb.record._msgjson: one control step's messages as JSON bytes, in C.
 *
 * The bytes are exactly what orjson.dumps gives for the dicts record/messages_out.py
 * builds (same keys in the same order, the same float text), without building the dicts:
 * tests/record/test_msgjson.py compares both on every step of real trials of every
 * engine. record/recorder.py uses this when it is built and falls back to the Python
 * builders otherwise (or for a step holding a value of another type).
 *
 * Floats: orjson writes the shortest text that reads back as the same double (the digits
 * of Python's repr), laid out its own way (record/shortest.cpp: std::to_chars' digits);
 * NaN and infinities are null. Only exact
 * float, int, bool, str and None are written; any other type raises TypeError (the
 * caller then takes the Python path, whose orjson refuses it the same way).
 *
 * Arithmetic done here (the robot-frame contact positions, roll/pitch/yaw) repeats
 * messages_out.py's and climb.geometry's float operations one by one; the build disables
 * fused multiply-adds (setup.py: -ffp-contract=off) and calls the C library's atan2 and
 * asin, which Python's math module calls too.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

typedef struct {
    char *p;
    Py_ssize_t n, cap;
} Buf;

static int grow(Buf *b, Py_ssize_t more) {
    if (b->n + more <= b->cap) return 0;
    Py_ssize_t cap = b->cap ? b->cap : 1024;
    while (cap < b->n + more) cap *= 2;
    char *p = PyMem_Realloc(b->p, cap);
    if (!p) { PyErr_NoMemory(); return -1; }
    b->p = p;
    b->cap = cap;
    return 0;
}

static int put(Buf *b, const char *s, Py_ssize_t n) {
    if (grow(b, n) < 0) return -1;
    memcpy(b->p + b->n, s, n);
    b->n += n;
    return 0;
}

#define PUT(b, lit) put((b), (lit), (Py_ssize_t)(sizeof(lit) - 1))

/* record/shortest.cpp */
extern int climb_format_double(double v, char *out);

static int put_double(Buf *b, double v) {
    if (!isfinite(v)) return PUT(b, "null");
    if (grow(b, 40) < 0) return -1;
    int n = climb_format_double(v, b->p + b->n);
    if (n < 0) { PyErr_SetString(PyExc_ValueError, "msgjson: cannot format a float"); return -1; }
    b->n += n;
    return 0;
}

static int put_str(Buf *b, PyObject *o) {
    Py_ssize_t n;
    const char *s = PyUnicode_AsUTF8AndSize(o, &n);
    if (!s) return -1;
    if (grow(b, 2 + 6 * n) < 0) return -1;
    char *w = b->p + b->n;
    *w++ = '"';
    for (Py_ssize_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        switch (c) {
        case '"': *w++ = '\\'; *w++ = '"'; break;
        case '\\': *w++ = '\\'; *w++ = '\\'; break;
        case '\n': *w++ = '\\'; *w++ = 'n'; break;
        case '\t': *w++ = '\\'; *w++ = 't'; break;
        case '\r': *w++ = '\\'; *w++ = 'r'; break;
        case '\b': *w++ = '\\'; *w++ = 'b'; break;
        case '\f': *w++ = '\\'; *w++ = 'f'; break;
        default:
            if (c < 0x20) {
                w += sprintf(w, "\\u%04x", c);
            } else {
                *w++ = (char)c;
            }
        }
    }
    *w++ = '"';
    b->n = w - b->p;
    return 0;
}

/* One value as orjson writes it: exact float, bool, int (64-bit), str, None. */
static int put_value(Buf *b, PyObject *o) {
    if (PyFloat_CheckExact(o)) return put_double(b, PyFloat_AS_DOUBLE(o));
    if (o == Py_None) return PUT(b, "null");
    if (o == Py_True) return PUT(b, "true");
    if (o == Py_False) return PUT(b, "false");
    if (PyLong_CheckExact(o)) {
        int overflow;
        long long v = PyLong_AsLongLongAndOverflow(o, &overflow);
        char tmp[32];
        if (overflow == 0) {
            if (v == -1 && PyErr_Occurred()) return -1;
            return put(b, tmp, snprintf(tmp, sizeof tmp, "%lld", v));
        }
        unsigned long long u = PyLong_AsUnsignedLongLong(o);
        if (u == (unsigned long long)-1 && PyErr_Occurred()) {
            PyErr_SetString(PyExc_TypeError, "integer out of orjson's 64-bit range");
            return -1;
        }
        return put(b, tmp, snprintf(tmp, sizeof tmp, "%llu", u));
    }
    if (PyUnicode_CheckExact(o)) return put_str(b, o);
    PyErr_Format(PyExc_TypeError, "msgjson: no fast path for %.80s", Py_TYPE(o)->tp_name);
    return -1;
}

/* {"x":..,"y":..,"z":..} (k = 3), with "w" (k = 4) or only x, y (k = 2) from a sequence;
   null for None. */
static const char *KEYS[4] = {"\"x\":", "\"y\":", "\"z\":", "\"w\":"};

static int put_vec(Buf *b, PyObject *seq, int k) {
    if (seq == Py_None) return PUT(b, "null");
    PyObject *fast = PySequence_Fast(seq, "msgjson: expected a sequence");
    if (!fast) return -1;
    if (PySequence_Fast_GET_SIZE(fast) < k) {
        Py_DECREF(fast);
        PyErr_SetString(PyExc_TypeError, "msgjson: a vector is too short");
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    int rc = PUT(b, "{");
    for (int i = 0; rc == 0 && i < k; i++) {
        if (i) rc = PUT(b, ",");
        if (rc == 0) rc = put(b, KEYS[i], 4);
        if (rc == 0) rc = put_value(b, items[i]);
    }
    if (rc == 0) rc = PUT(b, "}");
    Py_DECREF(fast);
    return rc;
}

/* A sequence's item as a double (for arithmetic): only exact floats and ints. */
static int item_double(PyObject *seq, Py_ssize_t i, double *out) {
    PyObject *o = PySequence_GetItem(seq, i);
    if (!o) return -1;
    int rc = 0;
    if (PyFloat_CheckExact(o)) *out = PyFloat_AS_DOUBLE(o);
    else if (PyLong_CheckExact(o)) { *out = PyLong_AsDouble(o); if (*out == -1.0 && PyErr_Occurred()) rc = -1; }
    else { PyErr_SetString(PyExc_TypeError, "msgjson: a coordinate is not a float"); rc = -1; }
    Py_DECREF(o);
    return rc;
}

static int put_timestamp(Buf *b, long long t_ns) {
    char tmp[80];
    int n = snprintf(tmp, sizeof tmp, "{\"sec\":%lld,\"nsec\":%lld}", t_ns / 1000000000LL, t_ns % 1000000000LL);
    return put(b, tmp, n);
}

static PyObject *take(Buf *b) {
    PyObject *out = PyBytes_FromStringAndSize(b->p, b->n);
    b->n = 0;
    return out;
}

static PyObject *attr(PyObject *o, const char *name) {
    return PyObject_GetAttrString(o, name);
}

/* ------------------------------------------------------------------ the messages */
static int frame_transform(Buf *b, long long t, PyObject *child, PyObject *tr, PyObject *rot) {
    if (PUT(b, "{\"timestamp\":") || put_timestamp(b, t)) return -1;
    if (PUT(b, ",\"parent_frame_id\":\"world\",\"child_frame_id\":") || put_value(b, child)) return -1;
    if (PUT(b, ",\"translation\":") || put_vec(b, tr, 3)) return -1;
    if (PUT(b, ",\"rotation\":") || put_vec(b, rot, 4) || PUT(b, "}")) return -1;
    return 0;
}

static int body_state(Buf *b, long long t, const char *body, PyObject *pos, PyObject *q, PyObject *lin, PyObject *ang) {
    double x, y, z, w;
    if (item_double(q, 0, &x) || item_double(q, 1, &y) || item_double(q, 2, &z) || item_double(q, 3, &w)) return -1;
    /* climb.geometry.quat_to_rpy */
    double sinr = 2.0 * (w * x + y * z);
    double cosr = 1.0 - 2.0 * (x * x + y * y);
    double roll = atan2(sinr, cosr);
    double sinp = 2.0 * (w * y - z * x);
    sinp = sinp > 1.0 ? 1.0 : (sinp < -1.0 ? -1.0 : sinp);
    double pitch = asin(sinp);
    double siny = 2.0 * (w * z + x * y);
    double cosy = 1.0 - 2.0 * (y * y + z * z);
    double yaw = atan2(siny, cosy);
    if (PUT(b, "{\"timestamp\":") || put_timestamp(b, t) || PUT(b, ",\"body\":\"")) return -1;
    if (put(b, body, (Py_ssize_t)strlen(body)) || PUT(b, "\",\"frame_id\":\"world\",\"pose\":{\"position\":")) return -1;
    if (put_vec(b, pos, 3) || PUT(b, ",\"orientation\":") || put_vec(b, q, 4)) return -1;
    if (PUT(b, "},\"linear_velocity_m_s\":") || put_vec(b, lin, 3)) return -1;
    if (PUT(b, ",\"angular_velocity_rad_s\":") || put_vec(b, ang, 3)) return -1;
    if (PUT(b, ",\"roll_rad\":") || put_double(b, roll) || PUT(b, ",\"pitch_rad\":") || put_double(b, pitch)) return -1;
    if (PUT(b, ",\"yaw_rad\":") || put_double(b, yaw) || PUT(b, "}")) return -1;
    return 0;
}

static int obstacle_states(Buf *b, long long t, PyObject *states, PyObject *obs, PyObject *slope) {
    PyObject *loads = attr(obs, "obstacle_loads_n");
    PyObject *p2body = attr(obs, "p2_body");
    PyObject *lmap = NULL, *fast = NULL, *zero = NULL;
    int rc = -1;
    if (!loads || !p2body) goto done;
    lmap = PyDict_New();
    if (!lmap) goto done;
    if (PyDict_MergeFromSeq2(lmap, loads, 1) < 0) goto done;
    zero = PyFloat_FromDouble(0.0);
    fast = PySequence_Fast(states, "msgjson: states must be a sequence");
    if (!zero || !fast) goto done;
    if (PUT(b, "{\"timestamp\":") || put_timestamp(b, t) || PUT(b, ",\"obstacles\":[")) goto done;
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(fast); i++) {
        PyObject *st = PySequence_Fast_GET_ITEM(fast, i);
        PyObject *sf = PySequence_Fast(st, "msgjson: a state must be a tuple");
        if (!sf) goto done;
        if (PySequence_Fast_GET_SIZE(sf) != 7) { Py_DECREF(sf); PyErr_SetString(PyExc_TypeError, "msgjson: a state has 7 fields"); goto done; }
        PyObject **f = PySequence_Fast_ITEMS(sf);
        PyObject *load = PyDict_GetItemWithError(lmap, f[0]);
        if (!load && PyErr_Occurred()) { Py_DECREF(sf); goto done; }
        int sup = PyObject_RichCompareBool(p2body, f[0], Py_EQ);
        int bad = sup < 0
            || (i && PUT(b, ","))
            || PUT(b, "{\"body\":") || put_value(b, f[0]) || PUT(b, ",\"shape\":") || put_value(b, f[1])
            || PUT(b, ",\"size_m\":") || put_vec(b, f[2], 3)
            || PUT(b, ",\"pose\":{\"position\":") || put_vec(b, f[3], 3) || PUT(b, ",\"orientation\":") || put_vec(b, f[4], 4)
            || PUT(b, "},\"linear_velocity_m_s\":") || put_vec(b, f[5], 3)
            || PUT(b, ",\"angular_velocity_rad_s\":") || put_vec(b, f[6], 3)
            || PUT(b, ",\"robot_load_n\":") || put_value(b, load ? load : zero)
            || (sup ? PUT(b, ",\"supports_p2\":true}") : PUT(b, ",\"supports_p2\":false}"));
        Py_DECREF(sf);
        if (bad) goto done;
    }
    if (PUT(b, "],\"ground_slope_deg\":") || put_value(b, slope) || PUT(b, "}")) goto done;
    rc = 0;
done:
    Py_XDECREF(loads); Py_XDECREF(p2body); Py_XDECREF(lmap); Py_XDECREF(fast); Py_XDECREF(zero);
    return rc;
}

/* messages_out.contacts_in_frame: frame = the step's RobotFrame (origin, q_inv). */
static int contacts(Buf *b, long long t, PyObject *list, PyObject *frame) {
    PyObject *origin = attr(frame, "origin"), *qi = attr(frame, "q_inv"), *fast = NULL;
    int rc = -1;
    double ox, oy, oz, qx, qy, qz, qw;
    if (!origin || !qi) goto done;
    if (item_double(origin, 0, &ox) || item_double(origin, 1, &oy) || item_double(origin, 2, &oz)) goto done;
    if (item_double(qi, 0, &qx) || item_double(qi, 1, &qy) || item_double(qi, 2, &qz) || item_double(qi, 3, &qw)) goto done;
    fast = PySequence_Fast(list, "msgjson: contacts must be a sequence");
    if (!fast) goto done;
    if (PUT(b, "{\"timestamp\":") || put_timestamp(b, t) || PUT(b, ",\"contacts\":[")) goto done;
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(fast); i++) {
        PyObject *c = PySequence_Fast_GET_ITEM(fast, i);
        if (!PyTuple_Check(c) || PyTuple_GET_SIZE(c) != 12) { PyErr_SetString(PyExc_TypeError, "msgjson: a contact has 12 fields"); goto done; }
        PyObject **f = &PyTuple_GET_ITEM(c, 0);
        double px, py, pz;
        if (item_double(f[4], 0, &px) || item_double(f[4], 1, &py) || item_double(f[4], 2, &pz)) goto done;
        double vx = px - ox, vy = py - oy, vz = pz - oz;
        double tx = 2.0 * (qy * vz - qz * vy);
        double ty = 2.0 * (qz * vx - qx * vz);
        double tz = 2.0 * (qx * vy - qy * vx);
        double rx = vx + qw * tx + (qy * tz - qz * ty);
        double ry = vy + qw * ty + (qz * tx - qx * tz);
        double rz = vz + qw * tz + (qx * ty - qy * tx);
        if ((i && PUT(b, ","))
            || PUT(b, "{\"body_a\":") || put_value(b, f[0]) || PUT(b, ",\"link_a\":") || put_value(b, f[1])
            || PUT(b, ",\"body_b\":") || put_value(b, f[2]) || PUT(b, ",\"link_b\":") || put_value(b, f[3])
            || PUT(b, ",\"position_world\":") || put_vec(b, f[4], 3)
            || PUT(b, ",\"position_robot\":{\"x\":") || put_double(b, rx) || PUT(b, ",\"y\":") || put_double(b, ry)
            || PUT(b, ",\"z\":") || put_double(b, rz)
            || PUT(b, "},\"normal_world\":") || put_vec(b, f[5], 3)
            || PUT(b, ",\"normal_force_n\":") || put_value(b, f[7])
            || PUT(b, ",\"friction_1_n\":") || put_value(b, f[8]) || PUT(b, ",\"friction_1_dir\":") || put_vec(b, f[9], 3)
            || PUT(b, ",\"friction_2_n\":") || put_value(b, f[10]) || PUT(b, ",\"friction_2_dir\":") || put_vec(b, f[11], 3)
            || PUT(b, ",\"distance_m\":") || put_value(b, f[6]) || PUT(b, "}"))
            goto done;
    }
    if (PUT(b, "]}")) goto done;
    rc = 0;
done:
    Py_XDECREF(origin); Py_XDECREF(qi); Py_XDECREF(fast);
    return rc;
}

static int stability(Buf *b, long long t, PyObject *obs) {
    static const char *names[] = {"s_rad", "theta_rad", "p1", "p2", "p3", "com", "p1_robot", "p2_robot",
                                  "p3_robot", "p_robot", "in_d2", "in_d1"};
    PyObject *v[12] = {0};
    int rc = -1;
    for (int i = 0; i < 12; i++)
        if (!(v[i] = attr(obs, names[i]))) goto done;
    if (PUT(b, "{\"timestamp\":") || put_timestamp(b, t) || PUT(b, ",\"s_rad\":") || put_value(b, v[0])) goto done;
    if (PUT(b, ",\"theta_rad\":[")) goto done;
    {
        PyObject *th = PySequence_Fast(v[1], "msgjson: theta_rad must be a sequence");
        if (!th) goto done;
        int bad = 0;
        for (Py_ssize_t i = 0; !bad && i < PySequence_Fast_GET_SIZE(th); i++)
            bad = (i && PUT(b, ",")) || put_value(b, PySequence_Fast_GET_ITEM(th, i));
        Py_DECREF(th);
        if (bad || PUT(b, "]")) goto done;
    }
    if (PUT(b, ",\"p1\":") || put_vec(b, v[2], 3) || PUT(b, ",\"p2\":") || put_vec(b, v[3], 3)
        || PUT(b, ",\"p3\":") || put_vec(b, v[4], 3) || PUT(b, ",\"com\":") || put_vec(b, v[5], 3)
        || PUT(b, ",\"p1_robot\":") || put_vec(b, v[6], 2) || PUT(b, ",\"p2_robot\":") || put_vec(b, v[7], 2)
        || PUT(b, ",\"p3_robot\":") || put_vec(b, v[8], 2) || PUT(b, ",\"p_robot\":") || put_vec(b, v[9], 2)
        || PUT(b, ",\"in_d2\":") || put_value(b, v[10]) || PUT(b, ",\"in_d1\":") || put_value(b, v[11]))
        goto done;
    {   /* Observation.in_d1_d2 = in_d1 and in_d2 */
        PyObject *both = PyObject_IsTrue(v[11]) ? v[10] : v[11];
        if (PUT(b, ",\"in_d1_d2\":") || put_value(b, both) || PUT(b, "}")) goto done;
    }
    rc = 0;
done:
    for (int i = 0; i < 12; i++) Py_XDECREF(v[i]);
    return rc;
}

static int command(Buf *b, long long t, PyObject *strategy, PyObject *cmd) {
    PyObject *m = attr(cmd, "motion"), *l = attr(cmd, "c_left_rad_s"), *r = attr(cmd, "c_right_rad_s"), *why = attr(cmd, "reason");
    int rc = -1;
    if (m && l && r && why
        && !(PUT(b, "{\"timestamp\":") || put_timestamp(b, t) || PUT(b, ",\"strategy\":") || put_value(b, strategy)
             || PUT(b, ",\"motion\":") || put_value(b, m) || PUT(b, ",\"c_left_rad_s\":") || put_value(b, l)
             || PUT(b, ",\"c_right_rad_s\":") || put_value(b, r) || PUT(b, ",\"reason\":") || put_value(b, why)
             || PUT(b, "}")))
        rc = 0;
    Py_XDECREF(m); Py_XDECREF(l); Py_XDECREF(r); Py_XDECREF(why);
    return rc;
}

/* messages_out.contact_window_msg: steps = [(t_ns, [contact with link_a, position_on_b,
   normal_on_b, normal_force_n]), ...]. */
static int window(Buf *b, long long t, PyObject *steps) {
    PyObject *fast = PySequence_Fast(steps, "msgjson: window must be a sequence");
    if (!fast) return -1;
    int rc = -1;
    if (PUT(b, "{\"timestamp\":") || put_timestamp(b, t) || PUT(b, ",\"steps\":[")) goto done;
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(fast); i++) {
        PyObject *step = PySequence_Fast_GET_ITEM(fast, i);
        if (!PyTuple_Check(step) || PyTuple_GET_SIZE(step) != 2) { PyErr_SetString(PyExc_TypeError, "msgjson: a window step is (t_ns, contacts)"); goto done; }
        long long ts = PyLong_AsLongLong(PyTuple_GET_ITEM(step, 0));
        if (ts == -1 && PyErr_Occurred()) goto done;
        if ((i && PUT(b, ",")) || PUT(b, "{\"timestamp\":") || put_timestamp(b, ts) || PUT(b, ",\"contacts\":[")) goto done;
        PyObject *cs = PySequence_Fast(PyTuple_GET_ITEM(step, 1), "msgjson: window contacts must be a sequence");
        if (!cs) goto done;
        int bad = 0;
        for (Py_ssize_t j = 0; !bad && j < PySequence_Fast_GET_SIZE(cs); j++) {
            /* a RawContact (12 fields) or the writer process's row of its four (link_a,
               position_on_b, normal_on_b, normal_force_n) */
            PyObject *c = PySequence_Fast_GET_ITEM(cs, j);
            PyObject *link, *pos, *nrm, *fn;
            if (PyTuple_Check(c) && PyTuple_GET_SIZE(c) == 12) {
                link = PyTuple_GET_ITEM(c, 1); pos = PyTuple_GET_ITEM(c, 4);
                nrm = PyTuple_GET_ITEM(c, 5); fn = PyTuple_GET_ITEM(c, 7);
            } else if (PyTuple_Check(c) && PyTuple_GET_SIZE(c) == 4) {
                link = PyTuple_GET_ITEM(c, 0); pos = PyTuple_GET_ITEM(c, 1);
                nrm = PyTuple_GET_ITEM(c, 2); fn = PyTuple_GET_ITEM(c, 3);
            } else {
                PyErr_SetString(PyExc_TypeError, "msgjson: a window contact is a RawContact or its 4-field row");
                bad = 1;
                break;
            }
            bad = (j && PUT(b, ",")) || PUT(b, "{\"link\":") || put_value(b, link)
                || PUT(b, ",\"position_world\":") || put_vec(b, pos, 3) || PUT(b, ",\"normal_world\":") || put_vec(b, nrm, 3)
                || PUT(b, ",\"normal_force_n\":") || put_value(b, fn) || PUT(b, "}");
        }
        Py_DECREF(cs);
        if (bad || PUT(b, "]}")) goto done;
    }
    if (PUT(b, "]}")) goto done;
    rc = 0;
done:
    Py_DECREF(fast);
    return rc;
}

/* step(rec) -> [(topic, bytes), ...]: rec a record.episode.StepRecord. */
static PyObject *step(PyObject *self, PyObject *rec) {
    (void)self;
    static const char *names[] = {"t_ns", "origin", "q", "lin", "ang", "states", "contacts", "window", "obs",
                                  "cmd", "strategy", "slope_deg"};
    PyObject *v[12] = {0}, *out = NULL, *frame = NULL, *sphere = NULL;
    Buf b = {0};
    for (int i = 0; i < 12; i++)
        if (!(v[i] = attr(rec, names[i]))) goto fail;
    long long t = PyLong_AsLongLong(v[0]);
    if (t == -1 && PyErr_Occurred()) goto fail;
    out = PyList_New(0);
    if (!out) goto fail;
#define EMIT(topic, expr) do { \
        if ((expr) < 0) goto fail; \
        PyObject *data_ = take(&b); \
        if (!data_) goto fail; \
        PyObject *pair_ = Py_BuildValue("(sN)", (topic), data_); \
        if (!pair_ || PyList_Append(out, pair_) < 0) { Py_XDECREF(pair_); goto fail; } \
        Py_DECREF(pair_); \
    } while (0)
    int has_window = PyObject_IsTrue(v[7]);
    if (has_window < 0) goto fail;
    if (has_window) EMIT("/contacts/window", window(&b, t, v[7]));
    sphere = PySequence_GetItem(v[5], 0);
    if (!sphere) goto fail;
    if (!PyTuple_Check(sphere) || PyTuple_GET_SIZE(sphere) != 7) { PyErr_SetString(PyExc_TypeError, "msgjson: a state has 7 fields"); goto fail; }
    PyObject *s_pos = PyTuple_GET_ITEM(sphere, 3), *s_q = PyTuple_GET_ITEM(sphere, 4),
             *s_lin = PyTuple_GET_ITEM(sphere, 5), *s_ang = PyTuple_GET_ITEM(sphere, 6);
    PyObject *robot_name = PyUnicode_FromString("robot"), *sphere_name = PyUnicode_FromString("sphere");
    if (!robot_name || !sphere_name) { Py_XDECREF(robot_name); Py_XDECREF(sphere_name); goto fail; }
    int r1 = frame_transform(&b, t, robot_name, v[1], v[2]);
    Py_DECREF(robot_name);
    if (r1 < 0) { Py_DECREF(sphere_name); goto fail; }
    { PyObject *data_ = take(&b); PyObject *pair_ = data_ ? Py_BuildValue("(sN)", "/tf", data_) : NULL;
      if (!pair_ || PyList_Append(out, pair_) < 0) { Py_XDECREF(pair_); Py_DECREF(sphere_name); goto fail; }
      Py_DECREF(pair_); }
    int r2 = frame_transform(&b, t, sphere_name, s_pos, s_q);
    Py_DECREF(sphere_name);
    if (r2 < 0) goto fail;
    { PyObject *data_ = take(&b); PyObject *pair_ = data_ ? Py_BuildValue("(sN)", "/tf", data_) : NULL;
      if (!pair_ || PyList_Append(out, pair_) < 0) { Py_XDECREF(pair_); goto fail; }
      Py_DECREF(pair_); }
    Py_ssize_t n_states = PySequence_Size(v[5]);
    if (n_states < 0) goto fail;
    for (Py_ssize_t i = 1; i < n_states; i++) {
        PyObject *st = PySequence_GetItem(v[5], i);
        if (!st) goto fail;
        if (!PyTuple_Check(st) || PyTuple_GET_SIZE(st) != 7) { Py_DECREF(st); PyErr_SetString(PyExc_TypeError, "msgjson: a state has 7 fields"); goto fail; }
        int r = frame_transform(&b, t, PyTuple_GET_ITEM(st, 0), PyTuple_GET_ITEM(st, 3), PyTuple_GET_ITEM(st, 4));
        Py_DECREF(st);
        if (r < 0) goto fail;
        PyObject *data_ = take(&b);
        PyObject *pair_ = data_ ? Py_BuildValue("(sN)", "/tf", data_) : NULL;
        if (!pair_ || PyList_Append(out, pair_) < 0) { Py_XDECREF(pair_); goto fail; }
        Py_DECREF(pair_);
    }
    EMIT("/robot/state", body_state(&b, t, "robot", v[1], v[2], v[3], v[4]));
    EMIT("/sphere/state", body_state(&b, t, "sphere", s_pos, s_q, s_lin, s_ang));
    EMIT("/obstacles/state", obstacle_states(&b, t, v[5], v[8], v[11]));
    frame = attr(v[8], "frame");
    if (!frame) goto fail;
    EMIT("/contacts", contacts(&b, t, v[6], frame));
    EMIT("/stability", stability(&b, t, v[8]));
    EMIT("/command", command(&b, t, v[10], v[9]));
#undef EMIT
    for (int i = 0; i < 12; i++) Py_XDECREF(v[i]);
    Py_XDECREF(frame); Py_XDECREF(sphere);
    PyMem_Free(b.p);
    return out;
fail:
    for (int i = 0; i < 12; i++) Py_XDECREF(v[i]);
    Py_XDECREF(frame); Py_XDECREF(sphere); Py_XDECREF(out);
    PyMem_Free(b.p);
    return NULL;
}

static PyObject *dumps_float(PyObject *self, PyObject *arg) {
    (void)self;
    Buf b = {0};
    if (put_value(&b, arg) < 0) { PyMem_Free(b.p); return NULL; }
    PyObject *out = PyBytes_FromStringAndSize(b.p, b.n);
    PyMem_Free(b.p);
    return out;
}

static PyMethodDef methods[] = {
    {"step", step, METH_O, "step(rec) -> [(topic, JSON bytes)]: a StepRecord's messages, as orjson writes the "
                           "dicts of record/messages_out.py."},
    {"dumps", dumps_float, METH_O, "dumps(value) -> bytes: one float, int, bool, str or None as orjson writes it."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_msgjson",
                                    "One control step's messages as JSON bytes (record/msgjson.c).", -1, methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__msgjson(void) { return PyModule_Create(&module); }
