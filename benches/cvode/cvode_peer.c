/*
 * cvode_peer.c -- the SUNDIALS CVODE peer of qcar's performance benchmarks.
 *
 * Solves exactly the equations of the Rust crates with CVODE (variable-order BDF, Newton
 * iteration, dense direct linear solver, analytic dense Jacobian), so that the two can be
 * compared at matched accuracy:
 *
 *   rig   the twin-tube damper of Ferdek & Luczko (2012) on the kinematic rig,
 *         x = a sin(2 pi f t), 3 states (p_A, p_B, p_C);
 *         Rust: crates/damper/src/{twin_tube,params,orifice,valve,rig,excitation}.rs
 *   qcar  the 7-state quarter car (z_s, v_s, z_u, v_u, p_A, p_B, p_C) with that damper on a
 *         tabulated ISO 8608 road exported by crates/vehicle/examples/export_road.rs;
 *         Rust: crates/vehicle/src/{quarter_car,params,iso8608,road}.rs
 *
 * Every formula below names the Rust function it mirrors; the floating-point operations are
 * written in the same order so that the right-hand sides agree to round-off.
 *
 * Interface (CLI, JSON on stdout, binary sample file): see benches/cvode/README.md.
 *
 * Built against SUNDIALS 6.x (Debian bookworm: 6.4.1) by benches/cvode/build.sh. C11.
 */
#define _POSIX_C_SOURCE 199309L

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_config.h>
#include <sundials/sundials_types.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#if SUNDIALS_VERSION_MAJOR < 6
#error "cvode_peer needs SUNDIALS >= 6 (SUNContext API)"
#endif
#if SUNDIALS_VERSION_MAJOR >= 7
#define PEER_COMM_NULL SUN_COMM_NULL
#else
#define PEER_COMM_NULL NULL
#endif

#define FRAC_2_PI 0.63661977236758134308 /* 2/pi, Rust std::f64::consts::FRAC_2_PI */
#define TAU 6.28318530717958647693       /* 2 pi, Rust std::f64::consts::TAU */

/* ------------------------------------------------------------------------------------ */
/* Damper parameters: TwinTubeParams::paper() (crates/damper/src/params.rs)              */
/* ------------------------------------------------------------------------------------ */

typedef struct {
    double l, a1, a2;
    double a_max[4];   /* AB, BA, BC, CB (CHANNELS order of twin_tube.rs) */
    double a_const[4]; /* the paper's delta0 rule, TwinTubeParams::const_areas */
    double delta0, delta1, delta2, beta, v0, vc0, rho0, p0, pa, bulk_modulus, mu, n, pk;
    int exact_law; /* 1: OrificeLaw::Exact, 0: OrificeLaw::Regularized { dp_t } */
    double dp_t;
    double p0_pow; /* p0^(1/n), TwinTube::new */
} Damper;

static void damper_paper(Damper *d, int exact_law, double dp_t) {
    d->l = 0.195;
    d->a1 = 5.03e-4;
    d->a2 = 6.16e-4;
    d->a_max[0] = 1.02e-5;  /* a_max_ab */
    d->a_max[1] = 2.04e-5;  /* a_max_ba */
    d->a_max[2] = 6.79e-6;  /* a_max_bc */
    d->a_max[3] = 6.79e-6;  /* a_max_cb */
    d->delta0 = 0.1;
    d->delta1 = 0.4;
    d->delta2 = 0.6;
    d->beta = 0.8;
    d->v0 = 9.0e-5;
    d->vc0 = 1.8e-4;
    d->rho0 = 980.0;
    d->p0 = 6.0e5;
    d->pa = 101325.0;
    d->bulk_modulus = 1.5e9;
    d->mu = 1e-5;
    d->n = 1.4;
    d->pk = 2.0e5;
    /* const_areas(): both piston-valve constants use Amax_BA, both base-valve ones Amax_CB */
    double piston = d->delta0 * d->a_max[1];
    double base = d->delta0 * d->a_max[3];
    d->a_const[0] = piston;
    d->a_const[1] = piston;
    d->a_const[2] = base;
    d->a_const[3] = base;
    d->exact_law = exact_law;
    d->dp_t = dp_t;
    d->p0_pow = pow(d->p0, 1.0 / d->n);
}

enum { A = 0, B = 1, C = 2 };
/* CHANNELS: (upstream, downstream) of AB, BA, BC, CB */
static const int CH_UP[4] = {A, B, B, C};
static const int CH_DOWN[4] = {B, A, C, B};
/* sign with which channel k enters the net inflow of chamber c, eq. (2.4) */
static const double CH_SIGN[4][3] = {{-1, 1, 0}, {1, -1, 0}, {0, -1, 1}, {0, 1, -1}};

/* valve.rs theta(): (2/pi) atan(mu (dp - pk)) H(dp - pk) and its derivative */
static inline void theta(double dp, double pk, double mu, double *t, double *dt) {
    double e = dp - pk;
    if (e <= 0.0) {
        *t = 0.0;
        *dt = 0.0;
        return;
    }
    double u = mu * e;
    *t = FRAC_2_PI * atan(u);
    *dt = FRAC_2_PI * mu / (1.0 + u * u);
}

/* OrificeLaw::shape(): s(dp) and ds/ddp for dp > 0, (0, 0) otherwise */
static inline void orifice_shape(const Damper *d, double dp, double *s, double *ds) {
    if (dp <= 0.0) {
        *s = 0.0;
        *ds = 0.0;
        return;
    }
    if (d->exact_law) {
        double r = sqrt(dp);
        *s = r;
        *ds = 0.5 / r;
    } else {
        double q = dp * dp + d->dp_t * d->dp_t;
        double q14 = sqrt(sqrt(q));
        *s = dp / q14;
        *ds = (0.5 * dp * dp + d->dp_t * d->dp_t) / (q * q14);
    }
}

/* TwinTube::density(), eq. (2.7) */
static inline double density(const Damper *d, double p) {
    return d->rho0 * exp((p - d->pa) / d->bulk_modulus);
}

/* TwinTube::channel(): m = beta A(dp) sqrt(2 rho_up) s(dp) and its partial derivatives */
static inline void channel(const Damper *d, int k, double p_up, double rho_up, double p_down,
                           double *m, double *dm_dup, double *dm_ddown) {
    double dp = p_up - p_down;
    if (dp <= 0.0) {
        *m = 0.0;
        *dm_dup = 0.0;
        *dm_ddown = 0.0;
        return;
    }
    /* Valve::area() with OpeningLaw::opening() */
    double t1, d1, t2, d2;
    theta(dp, 0.0, d->mu, &t1, &d1);
    theta(dp, d->pk, d->mu, &t2, &d2);
    double o = d->delta1 * t1 + d->delta2 * t2;
    double od = d->delta1 * d1 + d->delta2 * d2;
    double area = d->a_const[k] + d->a_max[k] * o;
    double d_area = d->a_max[k] * od;
    double s, ds;
    orifice_shape(d, dp, &s, &ds);
    double r = d->beta * sqrt(2.0 * rho_up);
    *m = r * area * s;
    double dm_ddp = r * (d_area * s + area * ds);
    *dm_dup = dm_ddp + *m / (2.0 * d->bulk_modulus);
    *dm_ddown = -dm_ddp;
}

/* TwinTube::reservoir_factor(): G(p_C) of eq. (2.15) and dG/dp_C */
static inline void reservoir_factor(const Damper *d, double pc, double *g, double *dg) {
    double k = d->bulk_modulus;
    double inv_n = 1.0 / d->n;
    double pc_inv_n = pow(pc, inv_n);
    double q = pc * pc_inv_n;
    double dq = (1.0 + inv_n) * pc_inv_n;
    double vd = d->v0 * d->p0_pow / pc_inv_n;
    double vc = d->vc0 + d->v0 - vd;
    double dvc = vd * inv_n / pc;
    double den = vc * d->n * q + k * d->v0 * d->p0_pow;
    double dden = d->n * (dvc * q + vc * dq);
    *g = k * d->n * q / den;
    *dg = k * d->n * (dq * den - q * dden) / (den * den);
}

/* net_inflows(), eq. (2.4) */
static inline void net_inflows(const double m[4], double net[3]) {
    net[A] = m[1] - m[0];
    net[B] = m[0] - m[1] + m[3] - m[2];
    net[C] = m[2] - m[3];
}

/* <TwinTube as Damper>::derivatives(), eq. (2.15) */
static void damper_derivatives(const Damper *d, double x, double v, const double *s, double *ds) {
    double rho[3] = {density(d, s[A]), density(d, s[B]), density(d, s[C])};
    double m[4], dum1, dum2;
    for (int k = 0; k < 4; k++) {
        int i = CH_UP[k], j = CH_DOWN[k];
        channel(d, k, s[i], rho[i], s[j], &m[k], &dum1, &dum2);
    }
    double net[3];
    net_inflows(m, net);
    double va = d->a1 * (d->l - x), vb = d->a2 * (d->l + x); /* working_volumes() */
    double k = d->bulk_modulus;
    double g, dg;
    reservoir_factor(d, s[C], &g, &dg);
    ds[A] = k / va * (net[A] / rho[A] + d->a1 * v);
    ds[B] = k / vb * (net[B] / rho[B] - d->a2 * v);
    ds[C] = net[C] / rho[C] * g;
}

/* <TwinTube as Damper>::force(), eq. (2.1): F = (p_A - p0) A1 - (p_B - p0) A2 */
static inline double damper_force(const Damper *d, const double *s) {
    return (s[A] - d->p0) * d->a1 - (s[B] - d->p0) * d->a2;
}

/* <TwinTube as Damper>::jacobian(): ds_ds (row-major 3x3), ds_dx, ds_dv; dF/ds = (A1, -A2, 0),
 * dF/dx = dF/dv = 0 */
static void damper_jacobian(const Damper *d, double x, double v, const double *s, double ds_ds[9],
                            double ds_dx[3], double ds_dv[3]) {
    double k = d->bulk_modulus;
    double rho[3] = {density(d, s[A]), density(d, s[B]), density(d, s[C])};
    double m[4], dup[4], ddown[4];
    for (int kk = 0; kk < 4; kk++) {
        int i = CH_UP[kk], j = CH_DOWN[kk];
        channel(d, kk, s[i], rho[i], s[j], &m[kk], &dup[kk], &ddown[kk]);
    }
    double net[3];
    net_inflows(m, net);
    double dnet[3][3] = {{0}};
    for (int kk = 0; kk < 4; kk++) {
        int up = CH_UP[kk], down = CH_DOWN[kk];
        for (int c = 0; c < 3; c++) {
            dnet[c][up] += CH_SIGN[kk][c] * dup[kk];
            dnet[c][down] += CH_SIGN[kk][c] * ddown[kk];
        }
    }
    double dq[3][3];
    for (int c = 0; c < 3; c++) {
        for (int j = 0; j < 3; j++) dq[c][j] = dnet[c][j] / rho[c];
        dq[c][c] -= net[c] / (rho[c] * k);
    }
    double va = d->a1 * (d->l - x), vb = d->a2 * (d->l + x);
    double g, dg;
    reservoir_factor(d, s[C], &g, &dg);
    for (int j = 0; j < 3; j++) {
        ds_ds[3 * A + j] = k / va * dq[A][j];
        ds_ds[3 * B + j] = k / vb * dq[B][j];
        ds_ds[3 * C + j] = g * dq[C][j];
    }
    ds_ds[3 * C + C] += net[C] / rho[C] * dg;
    double fa = k / va * (net[A] / rho[A] + d->a1 * v);
    double fb = k / vb * (net[B] / rho[B] - d->a2 * v);
    ds_dx[A] = fa * d->a1 / va;
    ds_dx[B] = -fb * d->a2 / vb;
    ds_dx[C] = 0.0;
    ds_dv[A] = k * d->a1 / va;
    ds_dv[B] = -k * d->a2 / vb;
    ds_dv[C] = 0.0;
}

/* ------------------------------------------------------------------------------------ */
/* Quarter car: Preset::Mathworks.params() (crates/vehicle/src/params.rs)                */
/* ------------------------------------------------------------------------------------ */

typedef struct {
    double clearance, k_lin, k_cubic;
} Stop;

/* StopParams::force(): F = k_lin d + k_cubic d^3 beyond the clearance, and dF/dtravel */
static inline void stop_force(const Stop *s, double travel, double *f, double *df) {
    double d = travel - s->clearance;
    if (d <= 0.0) {
        *f = 0.0;
        *df = 0.0;
        return;
    }
    *f = s->k_lin * d + s->k_cubic * d * d * d;
    *df = s->k_lin + 3.0 * s->k_cubic * d * d;
}

typedef struct {
    double ms, mu, ks, kt, ct, motion_ratio, x_static, g;
    Stop bump, rebound;
    double static_load, static_tyre_deflection;
} Car;

static void car_mathworks(Car *c) {
    c->ms = 300.0;
    c->mu = 60.0;
    c->ks = 16000.0;
    c->kt = 190000.0;
    c->ct = 0.0;
    c->motion_ratio = 1.0;
    c->x_static = 0.0;
    c->g = 9.80665;
    c->bump = (Stop){0.07, 1.0e5, 2.0e8};
    c->rebound = (Stop){0.08, 1.0e5, 2.0e8};
    c->static_load = (c->ms + c->mu) * c->g;         /* static_wheel_load() */
    c->static_tyre_deflection = c->static_load / c->kt; /* static_tyre_deflection() */
}

/* The tabulated ISO 8608 road (Iso8608Road) and the drive (Input::Road) */
typedef struct {
    uint64_t points;
    double ds, length, end_height;
    double *height, *slope;
    double speed, start, duration, rate;
} Road;

/* road.rs hermite(): cubic Hermite on [y0, y1] with slopes d0, d1, spacing dx, at t in [0,1] */
static inline void hermite(double y0, double d0, double y1, double d1, double dx, double t,
                           double *h, double *sl) {
    double t2 = t * t;
    double t3 = t2 * t;
    double h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    double h10 = t3 - 2.0 * t2 + t;
    double h01 = -2.0 * t3 + 3.0 * t2;
    double h11 = t3 - t2;
    *h = h00 * y0 + h10 * dx * d0 + h01 * y1 + h11 * dx * d1;
    double g00 = 6.0 * t2 - 6.0 * t;
    double g10 = 3.0 * t2 - 4.0 * t + 1.0;
    double g01 = -g00;
    double g11 = 3.0 * t2 - 2.0 * t;
    *sl = (g00 * y0 + g01 * y1) / dx + g10 * d0 + g11 * d1;
}

/* Iso8608Road::interpolate() */
static inline void road_interpolate(const Road *r, double s, double *h, double *sl) {
    uint64_t last = r->points - 2;
    double x = s / r->ds;
    double fl = floor(x);
    uint64_t i = fl > 0.0 ? (uint64_t)fl : 0; /* Rust's saturating cast */
    if (i > last) i = last;
    double t = x - (double)i;
    hermite(r->height[i], r->slope[i], r->height[i + 1], r->slope[i + 1], r->ds, t, h, sl);
}

/* <Iso8608Road as Road>::profile(): held at the ends with slope 0 */
static inline void road_profile(const Road *r, double s, double *h, double *sl) {
    if (isnan(s)) {
        *h = NAN;
        *sl = NAN;
    } else if (s < 0.0) {
        *h = r->height[0];
        *sl = 0.0;
    } else if (s > r->length) {
        *h = r->end_height;
        *sl = 0.0;
    } else {
        road_interpolate(r, s, h, sl);
    }
}

/* Input::at() for Input::Road */
static inline void ground_at(const Road *r, double t, double *dist, double *h, double *vel) {
    double s = r->start + r->speed * t;
    double sl;
    road_profile(r, s, h, &sl);
    *dist = s;
    *vel = sl * r->speed;
}

enum { ZS = 0, VS = 1, ZU = 2, VU = 3, N_MECH = 4 };

/* QuarterCar::forces() */
typedef struct {
    double distance, height, gvel, travel, stroke, stroke_velocity, damper, spring, stop, tyre,
        tyre_dyn, suspension_dyn;
    int contact;
} Forces;

static inline void car_forces(const Car *c, const Damper *d, const Road *r, double t,
                              const double *y, Forces *f) {
    ground_at(r, t, &f->distance, &f->height, &f->gvel);
    f->travel = y[ZS] - y[ZU];
    double rel_v = y[VS] - y[VU];
    f->stroke = c->x_static + c->motion_ratio * f->travel;
    f->stroke_velocity = c->motion_ratio * rel_v;
    f->damper = damper_force(d, y + N_MECH);
    double spring_dyn = -c->ks * f->travel;
    double fb, fr, dum;
    stop_force(&c->bump, -f->travel, &fb, &dum);
    stop_force(&c->rebound, f->travel, &fr, &dum);
    f->stop = fb - fr;
    f->suspension_dyn = spring_dyn + f->stop - c->motion_ratio * f->damper;
    double tyre_dd = f->height - y[ZU];
    double tyre_dyn_contact = c->kt * tyre_dd + c->ct * (f->gvel - y[VU]);
    f->contact = c->static_tyre_deflection + tyre_dd > 0.0 &&
                 c->static_load + tyre_dyn_contact > 0.0;
    f->tyre_dyn = f->contact ? tyre_dyn_contact : -c->static_load;
    f->spring = c->ms * c->g + spring_dyn;
    f->tyre = c->static_load + f->tyre_dyn;
}

/* ------------------------------------------------------------------------------------ */
/* The two problems as CVODE systems                                                     */
/* ------------------------------------------------------------------------------------ */

typedef struct {
    int qcar;             /* 0: rig, 1: quarter car */
    Damper damper;
    double amplitude, frequency; /* rig: Excitation::Sine */
    Car car;
    Road road;
} Problem;

/* Excitation::at() for Excitation::Sine: (x, v) = (a sin wt, a w cos wt) */
static inline void sine_at(const Problem *p, double t, double *x, double *v) {
    double w = TAU * p->frequency;
    double s = sin(w * t), c = cos(w * t);
    *x = p->amplitude * s;
    *v = p->amplitude * w * c;
}

static int rhs(sunrealtype t, N_Vector yv, N_Vector ydotv, void *user) {
    const Problem *p = user;
    const double *y = N_VGetArrayPointer(yv);
    double *dy = N_VGetArrayPointer(ydotv);
    if (!p->qcar) { /* RigSystem::rhs */
        double x, v;
        sine_at(p, t, &x, &v);
        damper_derivatives(&p->damper, x, v, y, dy);
        return 0;
    }
    /* <QuarterCar as OdeSystem>::rhs */
    Forces f;
    car_forces(&p->car, &p->damper, &p->road, t, y, &f);
    dy[ZS] = y[VS];
    dy[VS] = f.suspension_dyn / p->car.ms;
    dy[ZU] = y[VU];
    dy[VU] = (f.tyre_dyn - f.suspension_dyn) / p->car.mu;
    damper_derivatives(&p->damper, f.stroke, f.stroke_velocity, y + N_MECH, dy + N_MECH);
    return 0;
}

static int jac(sunrealtype t, N_Vector yv, N_Vector fy, SUNMatrix J, void *user, N_Vector t1,
               N_Vector t2, N_Vector t3) {
    (void)fy;
    (void)t1;
    (void)t2;
    (void)t3;
    const Problem *p = user;
    const double *y = N_VGetArrayPointer(yv);
    double ds_ds[9], ds_dx[3], ds_dv[3];
    SUNMatZero(J);
    if (!p->qcar) { /* RigSystem::jacobian */
        double x, v;
        sine_at(p, t, &x, &v);
        damper_jacobian(&p->damper, x, v, y, ds_ds, ds_dx, ds_dv);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) SM_ELEMENT_D(J, i, j) = ds_ds[3 * i + j];
        return 0;
    }
    /* <QuarterCar as OdeSystem>::jacobian */
    const Car *c = &p->car;
    const Damper *d = &p->damper;
    double mr = c->motion_ratio;
    Forces f;
    car_forces(c, d, &p->road, t, y, &f);
    damper_jacobian(d, f.stroke, f.stroke_velocity, y + N_MECH, ds_ds, ds_dx, ds_dv);
    const double df_ds[3] = {d->a1, -d->a2, 0.0}, df_dx = 0.0, df_dv = 0.0;
    double fb, dfb, fr, dfr;
    stop_force(&c->bump, -f.travel, &fb, &dfb);
    stop_force(&c->rebound, f.travel, &fr, &dfr);
    double d_stop = dfb + dfr;
    double dsusp_dtravel = -c->ks - d_stop - mr * mr * df_dx;
    double dsusp_drelv = -mr * mr * df_dv;
    double dtyre_dzu = f.contact ? -c->kt : 0.0;
    double dtyre_dvu = f.contact ? -c->ct : 0.0;
    double ms = c->ms, mu = c->mu;
    SM_ELEMENT_D(J, ZS, VS) = 1.0;
    SM_ELEMENT_D(J, ZU, VU) = 1.0;
    SM_ELEMENT_D(J, VS, ZS) = dsusp_dtravel / ms;
    SM_ELEMENT_D(J, VS, ZU) = -dsusp_dtravel / ms;
    SM_ELEMENT_D(J, VS, VS) = dsusp_drelv / ms;
    SM_ELEMENT_D(J, VS, VU) = -dsusp_drelv / ms;
    SM_ELEMENT_D(J, VU, ZS) = -dsusp_dtravel / mu;
    SM_ELEMENT_D(J, VU, ZU) = (dtyre_dzu + dsusp_dtravel) / mu;
    SM_ELEMENT_D(J, VU, VS) = -dsusp_drelv / mu;
    SM_ELEMENT_D(J, VU, VU) = (dtyre_dvu + dsusp_drelv) / mu;
    for (int j = 0; j < 3; j++) {
        double dsusp_ds = -mr * df_ds[j];
        SM_ELEMENT_D(J, VS, N_MECH + j) = dsusp_ds / ms;
        SM_ELEMENT_D(J, VU, N_MECH + j) = -dsusp_ds / mu;
    }
    for (int i = 0; i < 3; i++) {
        int r = N_MECH + i;
        SM_ELEMENT_D(J, r, ZS) = mr * ds_dx[i];
        SM_ELEMENT_D(J, r, ZU) = -mr * ds_dx[i];
        SM_ELEMENT_D(J, r, VS) = mr * ds_dv[i];
        SM_ELEMENT_D(J, r, VU) = -mr * ds_dv[i];
        for (int j = 0; j < 3; j++) SM_ELEMENT_D(J, r, N_MECH + j) = ds_ds[3 * i + j];
    }
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* Sample columns                                                                        */
/* ------------------------------------------------------------------------------------ */

#define NAME_LEN 24
static const char *RIG_COLUMNS[] = {"t_s", "x_m", "v_m_s", "force_n", "p_a_pa", "p_b_pa",
                                    "p_c_pa"};
#define RIG_NCOLS 7
/* the fields of vehicle::Sample, in its order (contact as 0/1) */
static const char *QCAR_COLUMNS[] = {
    "t_s",          "distance_m",     "road_height_m", "body_z_m",       "body_v_m_s",
    "body_a_m_s2",  "wheel_z_m",      "wheel_v_m_s",   "wheel_a_m_s2",   "suspension_travel_m",
    "damper_stroke_m", "damper_velocity_m_s", "damper_force_n", "spring_force_n",
    "stop_force_n", "tyre_force_n",   "contact",       "p_a_pa",         "p_b_pa",
    "p_c_pa"};
#define QCAR_NCOLS 20

/* RigSystem sink of rig::run: t, x, v, force, states */
static void rig_row(const Problem *p, double t, const double *y, double *row) {
    double x, v;
    sine_at(p, t, &x, &v);
    row[0] = t;
    row[1] = x;
    row[2] = v;
    row[3] = damper_force(&p->damper, y);
    row[4] = y[A];
    row[5] = y[B];
    row[6] = y[C];
}

/* QuarterCar::sample() */
static void qcar_row(const Problem *p, double t, const double *y, double *row) {
    const Car *c = &p->car;
    Forces f;
    car_forces(c, &p->damper, &p->road, t, y, &f);
    row[0] = t;
    row[1] = f.distance;
    row[2] = f.height;
    row[3] = y[ZS];
    row[4] = y[VS];
    row[5] = f.suspension_dyn / c->ms;
    row[6] = y[ZU];
    row[7] = y[VU];
    row[8] = (f.tyre_dyn - f.suspension_dyn) / c->mu;
    row[9] = f.travel;
    row[10] = f.stroke;
    row[11] = f.stroke_velocity;
    row[12] = f.damper;
    row[13] = f.spring;
    row[14] = f.stop;
    row[15] = f.tyre;
    row[16] = f.contact ? 1.0 : 0.0;
    row[17] = y[N_MECH + A];
    row[18] = y[N_MECH + B];
    row[19] = y[N_MECH + C];
}

/* ------------------------------------------------------------------------------------ */
/* Files                                                                                  */
/* ------------------------------------------------------------------------------------ */

static void die(const char *msg, const char *arg) {
    fprintf(stderr, "cvode_peer: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    exit(1);
}

static int read_exact(FILE *fp, void *buf, size_t n) { return fread(buf, 1, n, fp) == n; }

/* The road file of crates/vehicle/examples/export_road.rs (layout in README.md):
 * "QCROAD01", u64 points, f64 ds, f64 length, f64 end_height, f64 speed_m_s, f64 start_m,
 * f64 duration_s, f64 sample_rate_hz, f64 height[points], f64 slope[points]; little endian. */
static void read_road(const char *path, Road *r) {
    FILE *fp = fopen(path, "rb");
    if (!fp) die("cannot open the road file", path);
    char magic[8];
    double hdr[7];
    if (!read_exact(fp, magic, 8) || memcmp(magic, "QCROAD01", 8) != 0)
        die("not a qcar road file (magic QCROAD01 expected)", path);
    if (!read_exact(fp, &r->points, 8) || !read_exact(fp, hdr, sizeof hdr))
        die("truncated road header", path);
    r->ds = hdr[0];
    r->length = hdr[1];
    r->end_height = hdr[2];
    r->speed = hdr[3];
    r->start = hdr[4];
    r->duration = hdr[5];
    r->rate = hdr[6];
    /* vehicle::road::iso8608::MAX_GRID_POINTS = 2^25, and a table has at most that + 1 points */
    if (r->points < 2 || r->points > (1u << 25) + 1) die("bad number of road points", path);
    r->height = malloc(r->points * sizeof(double));
    r->slope = malloc(r->points * sizeof(double));
    if (!r->height || !r->slope) die("out of memory", NULL);
    if (!read_exact(fp, r->height, r->points * 8) || !read_exact(fp, r->slope, r->points * 8))
        die("truncated road table", path);
    fclose(fp);
    /* Iso8608Road::new: end_height = interpolate(length); check we agree with Rust */
    double h, sl;
    road_interpolate(r, r->length, &h, &sl);
    if (h != r->end_height) {
        fprintf(stderr, "cvode_peer: warning: end height %.17g differs from the file's %.17g\n",
                h, r->end_height);
    }
}

/* The sample file (layout in README.md): "QCSAMP01", u64 n_rows, u64 n_cols,
 * n_cols names of 24 bytes (NUL padded), n_rows x n_cols f64 row-major; little endian. */
static void write_samples(const char *path, const char *const *names, uint64_t ncols,
                          uint64_t nrows, const double *data) {
    FILE *fp = fopen(path, "wb");
    if (!fp) die("cannot create the sample file", path);
    fwrite("QCSAMP01", 1, 8, fp);
    fwrite(&nrows, 8, 1, fp);
    fwrite(&ncols, 8, 1, fp);
    for (uint64_t c = 0; c < ncols; c++) {
        char name[NAME_LEN] = {0};
        strncpy(name, names[c], NAME_LEN - 1);
        fwrite(name, 1, NAME_LEN, fp);
    }
    size_t n = (size_t)(nrows * ncols);
    if (fwrite(data, sizeof(double), n, fp) != n || fclose(fp) != 0)
        die("cannot write the sample file", path);
}

/* ------------------------------------------------------------------------------------ */
/* Main                                                                                   */
/* ------------------------------------------------------------------------------------ */

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void usage(void) {
    fprintf(stderr,
            "usage: cvode_peer rig  [--law regularized|exact] [--dp-t PA] [--amplitude M]\n"
            "                       [--frequency HZ] [--cycles N] [common options]\n"
            "       cvode_peer qcar --road ROAD.bin [--max-step-mode stop|limit|none]\n"
            "                       [--max-step S]\n"
            "                       [--law ...] [--dp-t PA] [common options]\n"
            "common: [--rtol R] [--atol-scale S | --atol PA] [--fd-jac] [--repeat N]\n"
            "        [--max-steps N]\n"
            "        [--out SAMPLES.bin]\n");
    exit(2);
}

static double parse_f(const char *s, const char *opt) {
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || *end || end == s || !isfinite(v)) die("not a number", opt);
    return v;
}

int main(int argc, char **argv) {
    if (argc < 2) usage();
    Problem p;
    memset(&p, 0, sizeof p);
    if (strcmp(argv[1], "rig") == 0) p.qcar = 0;
    else if (strcmp(argv[1], "qcar") == 0) p.qcar = 1;
    else usage();

    /* defaults: the paper's rig case and the iso_c_20ms scenario */
    int exact = 0, fd_jac = 0, repeat = 1, cycles = 4;
    double dp_t = 100.0, rtol = 1e-6, atol_scale = 1.0, max_step = 0.0;
    double atol_abs = 0.0; /* --atol: one absolute tolerance for every state (0: per state) */
    long max_steps = 10000000;
    const char *out = NULL, *road_path = NULL, *max_step_mode = "stop";
    p.amplitude = 0.05;
    p.frequency = 2.0;
    for (int i = 2; i < argc; i++) {
        const char *o = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_VAL() do { if (!val) die("missing value", o); i++; } while (0)
        if (!strcmp(o, "--law")) {
            NEED_VAL();
            if (!strcmp(val, "exact")) exact = 1;
            else if (!strcmp(val, "regularized")) exact = 0;
            else die("--law must be regularized or exact", val);
        } else if (!strcmp(o, "--dp-t")) {
            NEED_VAL();
            dp_t = parse_f(val, o);
            if (!(dp_t > 0)) die("--dp-t must be > 0", val);
        } else if (!strcmp(o, "--rtol")) {
            NEED_VAL();
            rtol = parse_f(val, o);
            if (!(rtol > 0 && rtol < 0.1)) die("--rtol must be in (0, 0.1)", val);
        } else if (!strcmp(o, "--atol-scale")) {
            NEED_VAL();
            atol_scale = parse_f(val, o);
            if (!(atol_scale > 0)) die("--atol-scale must be > 0", val);
        } else if (!strcmp(o, "--atol")) {
            NEED_VAL();
            atol_abs = parse_f(val, o);
            if (!(atol_abs > 0)) die("--atol must be > 0 (in the states' units)", val);
        } else if (!strcmp(o, "--repeat")) {
            NEED_VAL();
            repeat = atoi(val);
            if (repeat < 1) die("--repeat must be >= 1", val);
        } else if (!strcmp(o, "--max-steps")) {
            NEED_VAL();
            max_steps = atol(val);
            if (max_steps < 1) die("--max-steps must be >= 1", val);
        } else if (!strcmp(o, "--amplitude")) {
            NEED_VAL();
            p.amplitude = parse_f(val, o);
        } else if (!strcmp(o, "--frequency")) {
            NEED_VAL();
            p.frequency = parse_f(val, o);
        } else if (!strcmp(o, "--cycles")) {
            NEED_VAL();
            cycles = atoi(val);
            if (cycles < 1) die("--cycles must be >= 1", val);
        } else if (!strcmp(o, "--road")) {
            NEED_VAL();
            road_path = val;
        } else if (!strcmp(o, "--max-step-mode")) {
            NEED_VAL();
            max_step_mode = val;
            if (strcmp(val, "stop") && strcmp(val, "limit") && strcmp(val, "none"))
                die("--max-step-mode must be stop, limit or none", val);
        } else if (!strcmp(o, "--max-step")) {
            NEED_VAL();
            max_step = parse_f(val, o);
            if (!(max_step > 0)) die("--max-step must be > 0 [s]", val);
        } else if (!strcmp(o, "--fd-jac")) {
            fd_jac = 1;
        } else if (!strcmp(o, "--out")) {
            NEED_VAL();
            out = val;
        } else {
            die("unknown option", o);
        }
#undef NEED_VAL
    }
    damper_paper(&p.damper, exact, dp_t);
    if (!p.qcar && !(p.amplitude > 0 && p.amplitude < p.damper.l && p.frequency > 0))
        die("need 0 < amplitude < l and frequency > 0", NULL);

    /* output times: RigSettings::sine / sample_time and simulate()'s times */
    double duration, sample_dt;
    if (p.qcar) {
        if (!road_path) die("qcar needs --road ROAD.bin (crates/vehicle/examples/export_road.rs)",
                            NULL);
        car_mathworks(&p.car);
        read_road(road_path, &p.road);
        duration = p.road.duration;
        sample_dt = 1.0 / p.road.rate;
    } else {
        double period = 1.0 / p.frequency;
        duration = (double)cycles * period;
        sample_dt = period / 2000.0; /* DEFAULT_SAMPLES_PER_CYCLE */
    }
    uint64_t nsamp = (uint64_t)ceil(duration / sample_dt - 1e-9) + 1;
    int n = p.qcar ? 7 : 3;
    int ncols = p.qcar ? QCAR_NCOLS : RIG_NCOLS;
    double *rows = malloc(nsamp * ncols * sizeof(double));
    if (!rows) die("out of memory", NULL);

    /* initial state and absolute tolerances: atol_i = rtol * scale_i (SolverOptions::atol_for
     * with Damper::state_scales = p0 and QuarterCar::state_scales = [1e-2, 1e-1, 1e-2, 1e-1]) */
    SUNContext ctx;
    if (SUNContext_Create(PEER_COMM_NULL, &ctx)) die("SUNContext_Create failed", NULL);
    N_Vector y = N_VNew_Serial(n, ctx), y0 = N_VNew_Serial(n, ctx), atol = N_VNew_Serial(n, ctx);
    double *y0d = N_VGetArrayPointer(y0), *atold = N_VGetArrayPointer(atol);
    double scales[7];
    if (p.qcar) {
        /* QuarterCar::initial_state: both masses at the ground height at t = 0, at rest */
        double dist, h, gv;
        ground_at(&p.road, 0.0, &dist, &h, &gv);
        y0d[ZS] = h;
        y0d[VS] = 0.0;
        y0d[ZU] = h;
        y0d[VU] = 0.0;
        for (int i = 0; i < 3; i++) y0d[N_MECH + i] = p.damper.p0; /* rest_state */
        const double mech[4] = {1e-2, 1e-1, 1e-2, 1e-1};
        for (int i = 0; i < 4; i++) scales[i] = mech[i];
        for (int i = 0; i < 3; i++) scales[N_MECH + i] = p.damper.p0;
    } else {
        for (int i = 0; i < 3; i++) {
            y0d[i] = p.damper.p0;
            scales[i] = p.damper.p0;
        }
    }
    for (int i = 0; i < n; i++) atold[i] = atol_abs > 0 ? atol_abs : rtol * scales[i] * atol_scale;

    /* max step: mode "stop" = CVodeSetStopTime at every output, the method never steps over
     * one output interval (how diffsol's methods are held to a limit); "limit" =
     * CVodeSetMaxStep(--max-step, default the output interval): vehicle::simulate's own
     * limit, half the passing time of the road's shortest feature (QuarterCar::max_step),
     * outputs interpolated by CVODE (CV_NORMAL); "none" = no limit. */
    int mode_stop = p.qcar && !strcmp(max_step_mode, "stop");
    int mode_limit = p.qcar && !strcmp(max_step_mode, "limit");

    void *mem = CVodeCreate(CV_BDF, ctx);
    if (!mem) die("CVodeCreate failed", NULL);
    N_VScale(1.0, y0, y);
    if (CVodeInit(mem, rhs, 0.0, y)) die("CVodeInit failed", NULL);
    /* --atol: CVodeSStolerances(rtol, atol), CVODE's scalar set-up; else one per state */
    if (atol_abs > 0 ? CVodeSStolerances(mem, rtol, atol_abs) : CVodeSVtolerances(mem, rtol, atol))
        die("CVODE tolerances rejected", NULL);
    if (CVodeSetUserData(mem, &p) || CVodeSetMaxNumSteps(mem, max_steps))
        die("CVODE setup failed", NULL);
    SUNMatrix Jm = SUNDenseMatrix(n, n, ctx);
    SUNLinearSolver LS = SUNLinSol_Dense(y, Jm, ctx);
    if (CVodeSetLinearSolver(mem, LS, Jm)) die("CVodeSetLinearSolver failed", NULL);
    if (!fd_jac && CVodeSetJacFn(mem, jac)) die("CVodeSetJacFn failed", NULL);
    if (mode_limit && CVodeSetMaxStep(mem, max_step > 0 ? max_step : sample_dt))
        die("CVodeSetMaxStep failed", NULL);

    double *times = malloc(repeat * sizeof(double));
    int status = 0;
    double fail_t = 0.0;
    for (int rep = 0; rep < repeat; rep++) {
        double t0 = now_s();
        N_VScale(1.0, y0, y);
        if (CVodeReInit(mem, 0.0, y)) die("CVodeReInit failed", NULL);
        double *yd = N_VGetArrayPointer(y);
        /* sample 0 is the initial state, as in integrator::solve */
        if (p.qcar) qcar_row(&p, 0.0, y0d, rows);
        else rig_row(&p, 0.0, y0d, rows);
        double t = 0.0;
        for (uint64_t k = 1; k < nsamp; k++) {
            double tout = (double)k * sample_dt;
            if (tout > duration) tout = duration; /* sample_time(): last one exactly at the end */
            if (mode_stop) CVodeSetStopTime(mem, tout);
            int flag = CVode(mem, tout, y, &t, CV_NORMAL);
            if (flag < 0) {
                status = flag;
                fail_t = t;
                break;
            }
            if (p.qcar) qcar_row(&p, tout, yd, rows + k * ncols);
            else rig_row(&p, tout, yd, rows + k * ncols);
        }
        times[rep] = now_s() - t0;
        if (status) break;
    }

    long nst = 0, nfe = 0, nfeLS = 0, nje = 0, nsetups = 0, netf = 0, nni = 0, ncfn = 0;
    int qlast = 0;
    CVodeGetNumSteps(mem, &nst);
    CVodeGetNumRhsEvals(mem, &nfe);
    CVodeGetNumLinRhsEvals(mem, &nfeLS);
    CVodeGetNumJacEvals(mem, &nje);
    CVodeGetNumLinSolvSetups(mem, &nsetups);
    CVodeGetNumErrTestFails(mem, &netf);
    CVodeGetNumNonlinSolvIters(mem, &nni);
    CVodeGetNumNonlinSolvConvFails(mem, &ncfn);
    CVodeGetLastOrder(mem, &qlast);

    int nt = status ? 0 : repeat;
    double *sorted = malloc(repeat * sizeof(double));
    memcpy(sorted, times, repeat * sizeof(double));
    qsort(sorted, nt, sizeof(double), cmp_double);
    double median = nt ? (nt % 2 ? sorted[nt / 2] : 0.5 * (sorted[nt / 2 - 1] + sorted[nt / 2]))
                       : NAN;

    /* one JSON object on stdout (keys in README.md) */
    printf("{\"peer\":\"cvode\",\"sundials_version\":\"%s\",\"problem\":\"%s\",", SUNDIALS_VERSION,
           p.qcar ? "qcar" : "rig");
    printf("\"law\":\"%s\",\"dp_t_pa\":", exact ? "exact" : "regularized");
    if (exact) printf("null,");
    else printf("%.17g,", dp_t);
    printf("\"jacobian\":\"%s\",\"method\":\"CV_BDF, Newton, SUNLinSol_Dense\",",
           fd_jac ? "finite_difference" : "analytic");
    printf("\"rtol\":%.17g,\"atol\":[", rtol);
    for (int i = 0; i < n; i++) printf("%s%.17g", i ? "," : "", atold[i]);
    printf("],\"n_states\":%d,\"duration_s\":%.17g,\"sample_dt_s\":%.17g,\"n_samples\":%llu,",
           n, duration, sample_dt, (unsigned long long)nsamp);
    if (p.qcar) printf("\"max_step_mode\":\"%s\",", max_step_mode);
    if (p.qcar && mode_limit) printf("\"max_step_s\":%.17g,", max_step > 0 ? max_step : sample_dt);
    else printf("\"amplitude_m\":%.17g,\"frequency_hz\":%.17g,\"cycles\":%d,", p.amplitude,
                p.frequency, cycles);
    printf("\"status\":%s,", status ? "\"failed\"" : "\"ok\"");
    if (status) printf("\"cvode_flag\":%d,\"failed_at_s\":%.17g,", status, fail_t);
    printf("\"steps\":%ld,\"rhs_evals\":%ld,\"rhs_evals_fd_jac\":%ld,\"jac_evals\":%ld,"
           "\"lu_setups\":%ld,\"err_test_fails\":%ld,\"nonlin_iters\":%ld,"
           "\"nonlin_conv_fails\":%ld,\"last_order\":%d,",
           nst, nfe, nfeLS, nje, nsetups, netf, nni, ncfn, qlast);
    printf("\"repeat\":%d,\"solve_times_s\":[", repeat);
    for (int i = 0; i < nt; i++) printf("%s%.9g", i ? "," : "", times[i]);
    if (nt) printf("],\"solve_time_median_s\":%.9g,\"solve_time_min_s\":%.9g,"
                   "\"solve_time_max_s\":%.9g,",
                   median, sorted[0], sorted[nt - 1]);
    else printf("],\"solve_time_median_s\":null,\"solve_time_min_s\":null,"
                "\"solve_time_max_s\":null,");
    printf("\"out\":");
    if (out) {
        putchar('"');
        for (const char *c = out; *c; c++) { /* JSON string escapes */
            if (*c == '"' || *c == '\\') printf("\\%c", *c);
            else if ((unsigned char)*c < 0x20) printf("\\u%04x", (unsigned char)*c);
            else putchar(*c);
        }
        printf("\"}\n");
    } else {
        printf("null}\n");
    }

    if (out && !status)
        write_samples(out, p.qcar ? QCAR_COLUMNS : RIG_COLUMNS, ncols, nsamp, rows);

    free(sorted);
    free(times);
    free(rows);
    if (p.qcar) {
        free(p.road.height);
        free(p.road.slope);
    }
    CVodeFree(&mem);
    SUNLinSolFree(LS);
    SUNMatDestroy(Jm);
    N_VDestroy(y);
    N_VDestroy(y0);
    N_VDestroy(atol);
    SUNContext_Free(&ctx);
    return status ? 4 : 0;
}
