/* The per-ODE-step work of record/ode_world.py in C: one call runs a physics step's ODE
 * steps (contacts, their surfaces, the belt surface motion, the lugs' travel, the joints
 * and the solver), so that Python crosses into C once per physics step instead of dozens
 * of times per ODE step (a dCollide per near pair, a geom update per lug, three calls per
 * contact, as record/ode_world.py did at commit 16d7abf).
 *
 * Built by setuptools (setup.py, an ext_modules Extension) and loaded with ctypes by
 * record/ode_world.py; it is not a Python module and does not include Python.h. It does
 * not link against ODE: the world hands over the addresses of the ODE functions it calls
 * (from the ctypes binding, record/ode_binding.py), so the package builds and imports on
 * a machine without libode8 and this file needs no ODE headers. The struct layouts below
 * are ODE 0.16's (double precision), as record/ode_binding.py declares them; the world
 * checks them against the binding's (`climb_ode_layout`) before the first step.
 *
 * Floating point: compiled with -ffp-contract=off (no fused multiply-add unless written
 * as fma()), each formula in the order of the Python/numpy code it replaces, so that
 * every value ODE is given is bit-identical to what that code gave (see the comments at
 * `belt_motion`, and `climb_ode_mm` / `climb_ode_mv`, which the world checks against
 * numpy's matrix products on this machine before it relies on them).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef double dReal;
typedef void *dID;

typedef struct {
    int mode;
    dReal mu, mu2, rho, rho2, rhoN, bounce, bounce_vel, soft_erp, soft_cfm, motion1, motion2, motionN, slip1,
        slip2;
} dSurfaceParameters;

typedef struct {
    dReal pos[4], normal[4], depth;
    dID g1, g2;
    int side1, side2;
} dContactGeom;

typedef struct {
    dSurfaceParameters surface;
    dContactGeom geom;
    dReal fdir1[4];
} dContact;

typedef struct {
    dReal f1[4], t1[4], f2[4], t2[4];
} dJointFeedback;

/* The ODE functions used, as the world hands them over (ctypes function addresses). */
typedef struct {
    void (*joint_group_empty)(dID group);
    int (*collide)(dID o1, dID o2, int flags, dContactGeom *contact, int skip);
    dID (*joint_create_contact)(dID world, dID group, const dContact *contact);
    void (*joint_attach)(dID joint, dID body1, dID body2);
    void (*joint_set_feedback)(dID joint, dJointFeedback *feedback);
    void (*body_add_force)(dID body, dReal fx, dReal fy, dReal fz);
    int (*stepper)(dID world, dReal stepsize); /* dWorldQuickStep or dWorldStep */
    void (*geom_set_offset_position)(dID geom, dReal x, dReal y, dReal z);
    void (*geom_box_set_lengths)(dID geom, dReal lx, dReal ly, dReal lz);
} OdeApi;

#define MAX_CONTACTS_PER_PAIR 4
#define KIND_CHASSIS 0
#define KIND_BELT 1
#define KIND_SPROCKET 2
/* the most rows of a matrix product done here (`mm_rows_ok`, `mv_rows_ok` are at most this) */
#define MAX_CHECKED_ROWS 64

/* One world's step state: every array is owned by the Python world (numpy), which fills
 * the constants at construction. Mirrored field by field by `ode_binding.StepWorld` (ctypes). */
typedef struct {
    OdeApi api;
    dID world, group, robot;
    const dReal *robot_pos; /* dBodyGetPosition / dBodyGetRotation: ODE's own storage */
    const dReal *robot_rot; /* 3 x 4, row-major (dMatrix3) */
    int32_t n_sub;          /* ODE steps per physics step */
    int32_t n_pairs, n_robot_pairs, n_geoms, n_obstacles, n_lugs;
    dReal h; /* ODE step (s) */
    /* per pair */
    const dID *pair_geom1, *pair_geom2, *pair_body1, *pair_body2;
    const int32_t *pair_kind, *pair_robot, *pair_left;
    const int32_t *pair_ground; /* body A the robot, body B the ground */
    const dReal *pair_centre;  /* n_pairs x 3: a sprocket's centre in the body frame */
    const dReal *surface;      /* n_pairs x surface_doubles: each pair's surface template */
    int32_t surface_doubles;   /* the doubles of a Contact before its geom (mode, padding, surface) */
    /* culling (`candidates`) */
    dReal ground_normal[3], near_margin;
    const dReal *ground_m;            /* n_geoms x 6: (centre, half extents) in the body frame */
    const dReal *const *obstacle_pos; /* n_obstacles: dBodyGetPosition of each */
    const dReal *obstacle_reach2;     /* (robot radius + obstacle radius)^2 */
    const dReal *obstacle_m;          /* n_obstacles x n_geoms x 4: (centre, |centre|^2 - reach^2) */
    /* lugs */
    const int32_t *geom_lug;  /* n_geoms: the geom's lug index, or -1 */
    const dID *lug_geom;
    const dReal *lug_x0, *lug_y;
    dReal *lug_h;             /* the height ODE has (state) */
    const int32_t *lug_left;
    uint8_t *lug_dirty;       /* not yet where the belt's travel puts it */
    dReal grouser_h, com_h, taper_w, lug_x1, lug_thickness, lug_band;
    int32_t moving_lugs;
    /* belts and actuation (state) */
    int32_t pushing;
    dReal belt[2];            /* left, right: travel within half a pitch of rest */
    dReal omega[2];           /* sprocket commands (rad/s) */
    dReal sprocket_r, pitch, push[2];
    /* numpy-equivalent matrix products: row counts checked against numpy (0 = none) */
    int32_t mm_rows_ok, mv_rows_ok;
    int32_t cull;             /* 1: skip the pairs that cannot touch (0: collide every pair, a test's reference) */
    /* outputs: the contacts of the last ODE step */
    dContact *contacts;
    dJointFeedback *feedback;
    int64_t *pair_of;
    int32_t n_contacts;
    int32_t pending;          /* 1: contacts collided, their belt motion left to numpy */
    uint8_t *candidate;       /* n_pairs scratch */
    uint8_t *flat;            /* contact-capacity scratch */
} World;

/* Python's max(a, b) and min(a, b): the first argument unless the second is strictly
 * beyond it (fmax/fmin differ on signed zeros and NaN). */
static inline double py_max(double a, double b) { return b > a ? b : a; }
static inline double py_min(double a, double b) { return b < a ? b : a; }

/* numpy's add.reduce over three values (a (n, 3) array's sum(axis=1)): from 0.0, left to
 * right. Measured on numpy 2.4: ((0 + a) + b) + c for every row count. */
static inline double sum3(double a, double b, double c) { return ((0.0 + a) + b) + c; }

/* numpy's einsum("ij,ij->i", A, B) of two (n, 3) arrays (whatever their row strides), row
 * by row: its sum of products adds the first and third products, then the second, to the
 * output's 0.0 (numpy 2.4's einsum_sumprod loops, compiled for the x86-64 baseline, with
 * no fused multiply-add; measured as `climb_ode_mm`). */
static inline double einsum3(const double *a, const double *b) {
    return 0.0 + ((a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]);
}

/* numpy's A @ R.T for A (m, 3) contiguous and R the robot's rotation (a 3 x 4 dMatrix3
 * viewed as 3 x 3, so R.T has strides (8, 32)): numpy calls OpenBLAS, whose kernels on
 * x86-64 (Haswell and later) accumulate with fused multiply-adds. Found by comparing
 * candidate formulas with numpy on millions of random inputs (m = 1..64):
 * m = 1 (vector @ matrix, dgemv):  fma(a2, r2, fma(a0, r0, a1 r1));
 * m >= 2 (dgemm):                  fma(a2, r2, fma(a1, r1, a0 r0)).
 * out[i][j] = sum_k a[i][k] R[j][k]. The world checks this against numpy on its machine
 * (`mm_rows_ok`) and otherwise leaves those steps to numpy. */
void climb_ode_mm(const double *a, const double *rot, double *out, int32_t m) {
    for (int32_t i = 0; i < m; i++) {
        const double *x = a + 3 * i;
        for (int j = 0; j < 3; j++) {
            const double *r = rot + 4 * j;
            out[3 * i + j] = m == 1 ? fma(x[2], r[2], fma(x[0], r[0], x[1] * r[1]))
                                    : fma(x[2], r[2], fma(x[1], r[1], x[0] * r[0]));
        }
    }
}

/* numpy's A @ R[:, 0] for A (m, 3) contiguous (the vector has stride 32): m = 1 is a dot
 * product, (a0 x0 + a1 x1) + a2 x2; m >= 2 OpenBLAS's dgemv_t, fma(a2, x2, fma(a0, x0,
 * a1 x1)) (found and checked as `climb_ode_mm`). */
void climb_ode_mv(const double *a, const double *rot, double *out, int32_t m) {
    const double x0 = rot[0], x1 = rot[4], x2 = rot[8];
    for (int32_t i = 0; i < m; i++) {
        const double *v = a + 3 * i;
        out[i] = m == 1 ? (v[0] * x0 + v[1] * x1) + v[2] * x2 : fma(v[2], x2, fma(v[0], x0, v[1] * x1));
    }
}

/* Sizes and offsets (bytes) of the structs as compiled here, for the world to compare
 * with the ctypes binding's and its own `_Shim` before it relies on them. */
int64_t climb_ode_layout(int32_t which) {
    switch (which) {
    case 0: return (int64_t)sizeof(dContact);
    case 1: return (int64_t)offsetof(dContact, geom);
    case 2: return (int64_t)offsetof(dContact, fdir1);
    case 3: return (int64_t)sizeof(dJointFeedback);
    case 4: return (int64_t)sizeof(World);
    case 5: return (int64_t)offsetof(World, contacts);
    case 6: return (int64_t)offsetof(World, flat);
    case 7: return (int64_t)offsetof(dContactGeom, g1);
    default: return -1;
    }
}

/* Which pairs can touch (16d7abf's `OdeWorld._candidates`, its rule): a robot geom
 * and the ground when its body-axes box reaches within near_margin of the plane, a robot
 * geom and an obstacle when their bounding spheres do (and the obstacle is near the
 * robot), every other pair. Conservative: a skipped pair is apart, so dCollide would give
 * it no contact; its arithmetic therefore need not be Python's to the bit. */
static void candidates(World *w) {
    const dReal *r = w->robot_rot, *p = w->robot_pos;
    const int ng = w->n_geoms;
    const double nx = w->ground_normal[0], ny = w->ground_normal[1], nz = w->ground_normal[2];
    const double bx = nx * r[0] + ny * r[4] + nz * r[8], by = nx * r[1] + ny * r[5] + nz * r[9],
                 bz = nx * r[2] + ny * r[6] + nz * r[10];
    const double limit = w->near_margin - (nx * p[0] + ny * p[1] + nz * p[2]);
    const double abx = -fabs(bx), aby = -fabs(by), abz = -fabs(bz);
    uint8_t *c = w->candidate;
    for (int j = 0; j < ng; j++) {
        const dReal *m = w->ground_m + 6 * j;
        c[j] = m[0] * bx + m[1] * by + m[2] * bz + m[3] * abx + m[4] * aby + m[5] * abz < limit;
    }
    for (int i = 0; i < w->n_obstacles; i++) {
        const dReal *o = w->obstacle_pos[i];
        const double dx = o[0] - p[0], dy = o[1] - p[1], dz = o[2] - p[2];
        uint8_t *ci = c + ng * (i + 1);
        if (dx * dx + dy * dy + dz * dz < w->obstacle_reach2[i]) {
            const double qx = dx * r[0] + dy * r[4] + dz * r[8], qy = dx * r[1] + dy * r[5] + dz * r[9],
                         qz = dx * r[2] + dy * r[6] + dz * r[10];
            const double rhs = -(qx * qx + qy * qy + qz * qz);
            const dReal *m = w->obstacle_m + (size_t)4 * ng * i;
            for (int j = 0; j < ng; j++, m += 4)
                ci[j] = m[0] * (-2 * qx) + m[1] * (-2 * qy) + m[2] * (-2 * qz) + m[3] < rhs;
        } else {
            memset(ci, 0, (size_t)ng);
        }
    }
    memset(c + w->n_robot_pairs, 1, (size_t)(w->n_pairs - w->n_robot_pairs));
    if (!w->cull)
        memset(c, 1, (size_t)w->n_pairs);
}

/* Lug j at its rest x plus the belt's travel; the end lugs taper (height g at |x| <= X1 -
 * w, 0 at X1), each operation in `OdeWorld` 16d7abf's `_sync_lug` order:
 * h = max(g min(1, max(0, (X1 - |x|) / w)), 1e-6), z = (g - h / 2) - hz. */
static void sync_lug(World *w, int j) {
    const double x = w->lug_x0[j] + w->belt[w->lug_left[j] ? 0 : 1];
    const double h = py_max(w->grouser_h * py_min(1.0, py_max(0.0, (w->lug_x1 - fabs(x)) / w->taper_w)), 1e-6);
    if (h != w->lug_h[j]) {
        w->api.geom_box_set_lengths(w->lug_geom[j], w->lug_thickness, w->lug_band, h);
        w->lug_h[j] = h;
    }
    w->api.geom_set_offset_position(w->lug_geom[j], x, w->lug_y[j], w->grouser_h - h / 2 - w->com_h);
    w->lug_dirty[j] = 0;
}

/* fdir1, motion1 and motionN of every contact (record/ode_world.py's module docstring):
 * for the robot's contacts t = the belt's direction in the contact plane (y_robot x n,
 * normalised; the robot's x projected on the plane where n is along y), u = the belt
 * surface's velocity there (-omega r x_robot on a belt geom, omega y_robot x (p - c) on a
 * sprocket, 0 on the chassis), motion1 = -u . t, motionN = -u . n; 0 for the other
 * contacts. Operation by operation as numpy evaluated it at 16d7abf: elementwise products
 * and differences in the same order, sums of three from 0.0 (`sum3`), sqrt, and the two
 * matrix products through `climb_ode_mm` / `climb_ode_mv` with the row count numpy had
 * (all the contacts' flat rows, all the sprocket rows). Returns 1 (nothing written) when a
 * product has more rows than were checked against numpy: the world then does it. */
static int belt_motion(World *w) {
    const int n = w->n_contacts;
    const dReal *R = w->robot_rot, *P = w->robot_pos;
    const double x0 = R[0], x1 = R[4], x2 = R[8], y0 = R[1], y1 = R[5], y2 = R[9];
    int any_robot = 0, n_flat = 0, n_spr = 0;
    for (int i = 0; i < n; i++) {
        const int k = (int)w->pair_of[i];
        const double *nr = w->contacts[i].geom.normal;
        const double t0 = y1 * nr[2] - y2 * nr[1], t1 = y2 * nr[0] - y0 * nr[2], t2 = y0 * nr[1] - y1 * nr[0];
        const int flat = sqrt(sum3(t0 * t0, t1 * t1, t2 * t2)) < 1e-6;
        w->flat[i] = (uint8_t)flat;
        n_flat += flat;
        any_robot |= w->pair_robot[k];
        n_spr += w->pair_kind[k] == KIND_SPROCKET;
    }
    if (!any_robot)
        return 0; /* as at 16d7abf: the surface templates alone (fdir1 unused without FDir1) */
    if (n_flat > w->mv_rows_ok || n_spr > w->mm_rows_ok || n_flat > MAX_CHECKED_ROWS || n_spr > MAX_CHECKED_ROWS)
        return 1;
    /* the sprocket centres of the sprocket rows, P + C R^T (numpy: rp + centre @ R.T) */
    double centre_buf[3 * MAX_CHECKED_ROWS], pc_buf[3 * MAX_CHECKED_ROWS], dot_buf[MAX_CHECKED_ROWS],
        nf_buf[3 * MAX_CHECKED_ROWS];
    if (n_spr) {
        int s = 0;
        for (int i = 0; i < n; i++)
            if (w->pair_kind[w->pair_of[i]] == KIND_SPROCKET) {
                memcpy(pc_buf + 3 * s, w->pair_centre + 3 * w->pair_of[i], 3 * sizeof(double));
                s++;
            }
        climb_ode_mm(pc_buf, R, centre_buf, n_spr);
        for (int s2 = 0; s2 < n_spr; s2++)
            for (int c = 0; c < 3; c++) centre_buf[3 * s2 + c] = P[c] + centre_buf[3 * s2 + c];
    }
    /* the flat rows' n . x_robot (numpy: nrm[flat] @ x_b) */
    if (n_flat) {
        int f = 0;
        for (int i = 0; i < n; i++)
            if (w->flat[i]) {
                memcpy(nf_buf + 3 * f, w->contacts[i].geom.normal, 3 * sizeof(double));
                f++;
            }
        climb_ode_mv(nf_buf, R, dot_buf, n_flat);
    }
    const double r = w->sprocket_r;
    int s = 0, f = 0;
    for (int i = 0; i < n; i++) {
        dContact *ct = w->contacts + i;
        const int k = (int)w->pair_of[i];
        const double *nr = ct->geom.normal;
        double t0 = y1 * nr[2] - y2 * nr[1], t1 = y2 * nr[0] - y0 * nr[2], t2 = y0 * nr[1] - y1 * nr[0];
        double length = sqrt(sum3(t0 * t0, t1 * t1, t2 * t2));
        if (w->flat[i]) { /* the robot's x in the contact plane */
            const double d = dot_buf[f++];
            t0 = x0 - d * nr[0];
            t1 = x1 - d * nr[1];
            t2 = x2 - d * nr[2];
            length = sqrt(sum3(t0 * t0, t1 * t1, t2 * t2));
        }
        const int kind = w->pair_kind[k];
        const int is_spr = kind == KIND_SPROCKET;
        double u0, u1, u2;
        if (is_spr) {
            const double omega = w->omega[w->pair_left[k] ? 0 : 1];
            const double *c = centre_buf + 3 * s++;
            const double d0 = ct->geom.pos[0] - c[0], d1 = ct->geom.pos[1] - c[1], d2 = ct->geom.pos[2] - c[2];
            u0 = omega * (y1 * d2 - y2 * d1);
            u1 = omega * (y2 * d0 - y0 * d2);
            u2 = omega * (y0 * d1 - y1 * d0);
        } else if (kind == KIND_CHASSIS) {
            u0 = u1 = u2 = 0.0;
        } else {
            const double a = -(w->omega[w->pair_left[k] ? 0 : 1] * r);
            u0 = a * x0;
            u1 = a * x1;
            u2 = a * x2;
        }
        if (!w->pair_robot[k]) {
            ct->fdir1[0] = ct->fdir1[1] = ct->fdir1[2] = 0.0;
            ct->surface.motion1 = ct->surface.motionN = 0.0;
            continue;
        }
        /* numpy: t /= maximum(length, 1e-12) (NaN stays NaN) */
        const double div = (length >= 1e-12 || isnan(length)) ? length : 1e-12;
        t0 /= div;
        t1 /= div;
        t2 /= div;
        ct->fdir1[0] = t0;
        ct->fdir1[1] = t1;
        ct->fdir1[2] = t2;
        ct->surface.motion1 = -sum3(u0 * t0, u1 * t1, u2 * t2);
        ct->surface.motionN = -sum3(u0 * nr[0], u1 * nr[1], u2 * nr[2]);
    }
    return 0;
}

/* dJointGroupEmpty, then the contacts of this ODE step: dCollide on every pair that can
 * touch, in pair order (robot pairs first), a lug moved to its belt position just before
 * its first pair is collided; each contact's surface from its pair's template; the belt
 * motion. Returns 1 when the belt motion is left to the world (numpy); then w->pending = 1
 * and the world calls climb_ode_advance when it has done it. */
int32_t climb_ode_collide(World *w) {
    w->api.joint_group_empty(w->group);
    candidates(w);
    int n = 0;
    const int ng = w->n_geoms, nr = w->n_robot_pairs;
    for (int k = 0; k < w->n_pairs; k++) {
        if (!w->candidate[k])
            continue;
        if (k < nr) {
            const int lug = w->geom_lug[k % ng];
            if (lug >= 0 && w->lug_dirty[lug])
                sync_lug(w, lug);
        }
        const int got = w->api.collide(w->pair_geom1[k], w->pair_geom2[k], MAX_CONTACTS_PER_PAIR,
                                       &w->contacts[n].geom, (int)sizeof(dContact));
        for (int i = 0; i < got; i++) w->pair_of[n + i] = k;
        n += got;
    }
    w->n_contacts = n;
    const size_t size = sizeof(double) * (size_t)w->surface_doubles;
    for (int i = 0; i < n; i++)
        memcpy(&w->contacts[i].surface, w->surface + (size_t)w->surface_doubles * w->pair_of[i], size);
    w->pending = n ? belt_motion(w) : 0;
    return w->pending;
}

/* The rest of an ODE step after its contacts: a contact joint per contact (with its
 * feedback), the push, the solver, the belts' travel (kept within half a pitch of rest:
 * b - omega r h, put back by one pitch) and the lugs marked to follow it. */
void climb_ode_advance(World *w) {
    w->pending = 0;
    for (int i = 0; i < w->n_contacts; i++) {
        const int k = (int)w->pair_of[i];
        dID joint = w->api.joint_create_contact(w->world, w->group, w->contacts + i);
        w->api.joint_attach(joint, w->pair_body1[k], w->pair_body2[k]);
        w->api.joint_set_feedback(joint, w->feedback + i);
    }
    if (w->pushing)
        w->api.body_add_force(w->robot, w->push[0], w->push[1], 0.0);
    w->api.stepper(w->world, w->h);
    const double half = w->pitch / 2;
    for (int s = 0; s < 2; s++) {
        double b = w->belt[s] - w->omega[s] * w->sprocket_r * w->h;
        if (b > half || b < -half)
            b -= copysign(w->pitch, b);
        w->belt[s] = b;
    }
    if (w->moving_lugs)
        memset(w->lug_dirty, 1, (size_t)w->n_lugs);
}

/* Up to n ODE steps; returns how many were completed. Fewer than n: the next step's
 * contacts are collided (w->pending = 1) and their belt motion is left to the world,
 * which then calls climb_ode_advance and the rest of the steps. */
int32_t climb_ode_steps(World *w, int32_t n) {
    for (int32_t i = 0; i < n; i++) {
        if (climb_ode_collide(w))
            return i;
        climb_ode_advance(w);
    }
    return n;
}

/* The contacts of the last ODE step as the world reports them, in contact order
 * (OdeWorld._raw at 16d7abf, numpy, operation by operation): per contact 16 doubles,
 * position (3), normal (3, ODE's, from B towards A), distance (-depth), normal force
 * fn = f1 . n, friction fr1 = f1 . t1 along t1 (3), fr2 = f1 . t2 along t2 = n x t1 (3),
 * f1 the contact joint's force on body A and each dot product numpy's einsum (`einsum3`);
 * t1 is the contact's fdir1 for the robot's contacts, else (ODE chose its own) the unit
 * vector of the contact plane nearest x (or y when |n_x| > 0.7). With only_ground, only the
 * robot-ground contacts whose normal force exceeds min_force_n (NaN included, as
 * `fn <= min` is false for it). Writes each contact's pair to pair_out; returns the count. */
int32_t climb_ode_read(const World *w, int32_t only_ground, double min_force_n, double *out, int64_t *pair_out) {
    int32_t m = 0;
    for (int i = 0; i < w->n_contacts; i++) {
        const dContact *ct = w->contacts + i;
        const int64_t k = w->pair_of[i];
        const double *nr = ct->geom.normal, *f = w->feedback[i].f1;
        const double fn = einsum3(f, nr);
        if (only_ground && (!w->pair_ground[k] || fn <= min_force_n))
            continue;
        double t[3];
        if (w->pair_robot[k]) {
            t[0] = ct->fdir1[0];
            t[1] = ct->fdir1[1];
            t[2] = ct->fdir1[2];
        } else {
            const double a[3] = {fabs(nr[0]) > 0.7 ? 0.0 : 1.0, fabs(nr[0]) > 0.7 ? 1.0 : 0.0, 0.0};
            const double d = einsum3(a, nr);
            const double t0 = a[0] - d * nr[0], t1 = a[1] - d * nr[1], t2 = a[2] - d * nr[2];
            const double length = sqrt(sum3(t0 * t0, t1 * t1, t2 * t2));
            t[0] = t0 / length;
            t[1] = t1 / length;
            t[2] = t2 / length;
        }
        const double u[3] = {nr[1] * t[2] - nr[2] * t[1], nr[2] * t[0] - nr[0] * t[2], nr[0] * t[1] - nr[1] * t[0]};
        double *o = out + 16 * m;
        o[0] = ct->geom.pos[0];
        o[1] = ct->geom.pos[1];
        o[2] = ct->geom.pos[2];
        o[3] = nr[0];
        o[4] = nr[1];
        o[5] = nr[2];
        o[6] = -ct->geom.depth;
        o[7] = fn;
        o[8] = einsum3(f, t);
        o[9] = t[0];
        o[10] = t[1];
        o[11] = t[2];
        o[12] = einsum3(f, u);
        o[13] = u[0];
        o[14] = u[1];
        o[15] = u[2];
        pair_out[m++] = k;
    }
    return m;
}
