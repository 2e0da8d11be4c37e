/* A straightforward C11 implementation of the safb closed-loop tick
 * (MODEL.md §2 dynamics, §2 rotor map + clip, §4 the paper's law, §4.1 the
 * tick: command, rotor map and clip, adaptation on the clipped inputs, RK4),
 * with the same checks as safb (finite state and Ωr, effectiveness
 * estimates finite and > 0, cos φ cos θ > 0, finite commands), and a timing
 * harness that mirrors the criterion benches: the same moving trajectory
 * (benches/src/lib.rs), replayed from a fresh copy every 1000 calls,
 * results consumed through an empty asm barrier.
 *
 * Plain C: one function per stage, glibc sin/cos (gcc folds each angle's
 * pair into one sincos call), no intrinsics, no hand vectorisation, no
 * flags beyond -std=c11 -O3 (baseline x86-64, as cargo).
 *
 * The stage functions are `static inline`, and each bench has its own timing
 * function. tick_old.c, the first version, had neither: gcc then kept
 * `derivative` out of line (four calls a tick), so each RK4 stage went
 * through memory: its scalar stores of k were reloaded by the vectorised
 * axpy and the final sum (store-forwarding stalls), every live value was
 * spilled around the calls, and cos φ·cos θ of the law could not be shared
 * with the first stage's sincos (two extra cos calls a tick). Same
 * arithmetic, same trajectory bit for bit; BENCHMARKS.md, "The C bar",
 * compares the two.
 *
 *   gcc -std=c11 -O3 -DREAL=double benches/c/tick.c -o tick_f64 -lm
 *   ./tick_f64                     all five benches, as benches/c/run.sh prints them
 *   ./tick_f64 sim_10s tick        only these (controller derivative rk4_step tick sim_10s)
 *   ./tick_f64 final               the state, Ωr and estimates after figure 2 (10 000 ticks)
 *                                  and after the moving scenario (1 000), for benches/c/check.py
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <tgmath.h>
#include <time.h>

#ifndef REAL
#define REAL double
#endif
typedef REAL real;
#define R(x) ((real)(x))

/* x: phi theta psi | phidot thetadot psidot | x y z | xdot ydot zdot */
typedef struct { real att[3], rate[3], pos[3], vel[3]; } state;
typedef struct { real u1, u2, u3, u4; } input;

typedef struct {
    real g, m, l, ix, iy, iz, jr, b, d, wmax2; /* wmax2 < 0: no limit */
    real a1, a2, a3, a4, a5, b1, b2, b3;
} plant;

typedef struct {
    real c2, c4, c6, c8;
    real gamma[10];
    real phi[10]; /* estimates phi1..phi10 */
    real sp[4];   /* set-points roll, pitch, yaw, altitude */
    real dt;
} controller;

typedef struct { plant p; controller c; state x; real omega_r; long k; } closed_loop;

static inline void consume(const void *p) { __asm__ volatile("" : : "r"(p) : "memory"); }

static inline plant plant_paper(double thrust_to_weight) {
    plant p = {R(9.81), R(0.65), R(0.23), R(7.5e-3), R(7.5e-3), R(1.3e-3), R(6.5e-5), R(3.13e-5), R(7.5e-7), R(-1)};
    if (thrust_to_weight > 0) {
        real hover = sqrt(p.m * p.g / (R(4) * p.b));
        real w = hover * sqrt(R(thrust_to_weight));
        p.wmax2 = w * w;
    }
    p.a1 = (p.iy - p.iz) / p.ix; p.a2 = p.jr / p.ix; p.a3 = (p.iz - p.ix) / p.iy; p.a4 = p.jr / p.iy;
    p.a5 = (p.ix - p.iy) / p.iz; p.b1 = p.l / p.ix; p.b2 = p.l / p.iy; p.b3 = R(1) / p.iz;
    return p;
}

static inline controller controller_paper(const plant *p, real c2, real c4, real c6, real c8, real dt) {
    controller c = {c2, c4, c6, c8, {0}, {p->b1, p->a2, p->a1, p->b2, -p->a4, p->a3, p->b3, p->a5, p->g, R(1) / p->m},
                    {0}, dt};
    for (int i = 0; i < 10; i++) c.gamma[i] = R(0.01);
    return c;
}

static inline void derivative(const plant *p, const state *x, const input *u, real wr, state *dx) {
    real sphi = sin(x->att[0]), cphi = cos(x->att[0]);
    real sth = sin(x->att[1]), cth = cos(x->att[1]);
    real sps = sin(x->att[2]), cps = cos(x->att[2]);
    real pd = x->rate[0], td = x->rate[1], sd = x->rate[2];
    real ta = u->u1 / p->m;
    memcpy(dx->att, x->rate, sizeof dx->att);
    dx->rate[0] = p->a1 * td * sd - p->a2 * td * wr + p->b1 * u->u2;
    dx->rate[1] = p->a3 * pd * sd + p->a4 * pd * wr + p->b2 * u->u3;
    dx->rate[2] = p->a5 * pd * td + p->b3 * u->u4;
    memcpy(dx->pos, x->vel, sizeof dx->pos);
    dx->vel[0] = (cphi * sth * cps + sphi * sps) * ta;
    dx->vel[1] = (cphi * sth * sps - sphi * cps) * ta;
    dx->vel[2] = cphi * cth * ta - p->g;
}

static inline void axpy(state *out, const state *x, const state *k, real h) {
    const real *xs = (const real *)x, *ks = (const real *)k;
    real *o = (real *)out;
    for (int i = 0; i < 12; i++) o[i] = xs[i] + h * ks[i];
}

static inline void rk4(const plant *p, state *x, const input *u, real wr, real h) {
    state k1, k2, k3, k4, t;
    derivative(p, x, u, wr, &k1);
    axpy(&t, x, &k1, h * R(0.5)); derivative(p, &t, u, wr, &k2);
    axpy(&t, x, &k2, h * R(0.5)); derivative(p, &t, u, wr, &k3);
    axpy(&t, x, &k3, h);          derivative(p, &t, u, wr, &k4);
    real *xs = (real *)x;
    const real *a = (real *)&k1, *b = (real *)&k2, *c = (real *)&k3, *d = (real *)&k4;
    for (int i = 0; i < 12; i++) xs[i] += h / R(6) * (a[i] + R(2) * (b[i] + c[i]) + d[i]);
}

/* The paper's law: U from x, the estimates and Ωr; then Euler adaptation on `applied`.
 * Returns 0, or an error code (nothing changed). */
typedef struct { input u; real cc; } command;

static inline int command_paper(const controller *c, const state *x, real wr, command *out) {
    const real *xs = (const real *)x;
    for (int i = 0; i < 12; i++) if (!isfinite(xs[i])) return 1;
    if (!isfinite(wr)) return 1;
    const real *f = c->phi;
    if (!(isfinite(f[0]) && f[0] > 0) || !(isfinite(f[3]) && f[3] > 0) || !(isfinite(f[6]) && f[6] > 0) ||
        !(isfinite(f[9]) && f[9] > 0)) return 2;
    real phi = x->att[0], th = x->att[1], ps = x->att[2];
    real pd = x->rate[0], td = x->rate[1], sd = x->rate[2];
    real cc = cos(phi) * cos(th);
    if (!(cc > 0)) return 3;
    input u;
    u.u1 = (f[8] - (x->pos[2] - c->sp[3]) - c->c8 * x->vel[2]) / (f[9] * cc);
    u.u2 = (f[1] * td * wr - f[2] * td * sd - (phi - c->sp[0]) - c->c2 * pd) / f[0];
    u.u3 = (f[4] * pd * wr - f[5] * pd * sd - (th - c->sp[1]) - c->c4 * td) / f[3];
    u.u4 = (-f[7] * pd * td - (ps - c->sp[2]) - c->c6 * sd) / f[6];
    if (!isfinite(u.u1) || !isfinite(u.u2) || !isfinite(u.u3) || !isfinite(u.u4)) return 4;
    out->u = u;
    out->cc = cc;
    return 0;
}

static inline int adapt_paper(controller *c, const state *x, real wr, const command *cmd, const input *a) {
    if (!isfinite(a->u1) || !isfinite(a->u2) || !isfinite(a->u3) || !isfinite(a->u4)) return 1;
    real pd = x->rate[0], td = x->rate[1], sd = x->rate[2], zd = x->vel[2], dt = c->dt;
    const real *g = c->gamma;
    real *f = c->phi;
    f[0] += dt * g[0] * pd * a->u2;
    f[1] += dt * -g[1] * pd * td * wr;
    f[2] += dt * g[2] * pd * td * sd;
    f[3] += dt * g[3] * td * a->u3;
    f[4] += dt * -g[4] * pd * td * wr;
    f[5] += dt * g[5] * pd * td * sd;
    f[6] += dt * g[6] * sd * a->u4;
    f[7] += dt * g[7] * pd * td * sd;
    f[8] += dt * -g[8] * zd;
    f[9] += dt * g[9] * zd * cmd->cc * a->u1;
    return 0;
}

static inline int update_paper(controller *c, const state *x, real wr, input *u) {
    command cmd;
    int e = command_paper(c, x, wr, &cmd);
    if (e) return e;
    e = adapt_paper(c, x, wr, &cmd, &cmd.u);
    if (e) return e;
    *u = cmd.u;
    return 0;
}

/* Rotor map, clip to [0, wmax2], what the clipped speeds give, and Ωr. */
static inline bool actuate(const plant *p, const input *u, input *applied, real *wr) {
    real coll = u->u1 / p->b * R(0.25), yaw = u->u4 / p->d * R(0.25);
    real roll = u->u2 / p->b * R(0.5), pitch = u->u3 / p->b * R(0.5);
    real w[4] = {coll - yaw - pitch, coll + yaw - roll, coll - yaw + pitch, coll + yaw + roll};
    bool sat = false;
    for (int i = 0; i < 4; i++) {
        real c = w[i];
        if (!isfinite(c) || c < 0) c = 0;
        else if (p->wmax2 >= 0 && c > p->wmax2) c = p->wmax2;
        sat |= c != w[i];
        w[i] = c;
    }
    applied->u1 = p->b * (w[0] + w[1] + w[2] + w[3]);
    applied->u2 = p->b * (w[3] - w[1]);
    applied->u3 = p->b * (w[2] - w[0]);
    applied->u4 = p->d * (w[1] + w[3] - w[0] - w[2]);
    *wr = sqrt(w[1]) + sqrt(w[3]) - sqrt(w[0]) - sqrt(w[2]);
    return sat;
}

typedef struct { state x; real wr; input u; } sample;

static inline int tick(closed_loop *s, sample *row) {
    command cmd;
    int e = command_paper(&s->c, &s->x, s->omega_r, &cmd);
    if (e) return e;
    input applied;
    real wr;
    actuate(&s->p, &cmd.u, &applied, &wr);
    e = adapt_paper(&s->c, &s->x, s->omega_r, &cmd, &applied);
    if (e) return e;
    if (row) { row->x = s->x; row->wr = s->omega_r; row->u = applied; }
    rk4(&s->p, &s->x, &applied, wr, s->c.dt);
    s->omega_r = wr;
    s->k++;
    return 0;
}

/* benches/src/lib.rs moving_scenario: gains of figures 5-10, rotor limit T/W = 2. */
static closed_loop moving(void) {
    closed_loop s = {plant_paper(2.0), {0}, {{R(0.3), R(-0.2), R(0.25)}, {R(-0.5), 0, 0}, {0, 0, R(-0.5)}, {R(0.3), 0, 0}},
                     0, 0};
    s.c = controller_paper(&s.p, R(2), R(2), R(2), R(0.01), R(1e-3));
    return s;
}

/* Figure 2: phi(0) = 0.1, c2 = 2, c4 = c6 = c8 = 0.01, no rotor limit. */
static closed_loop fig2(void) {
    closed_loop s = {plant_paper(0), {0}, {{R(0.1), 0, 0}, {0}, {0}, {0}}, 0, 0};
    s.c = controller_paper(&s.p, R(2), R(0.01), R(0.01), R(0.01), R(1e-3));
    return s;
}

#define N 1000
static sample traj[N];

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* One function per bench (each its own inlining budget), ns per call for `iters` calls:
 * the moving trajectory's samples in order, from a fresh copy every N calls. */
#define REPLAY(body)                                                   \
    closed_loop fresh = moving();                                      \
    double t0 = now();                                                 \
    for (long done = 0; done < iters;) {                               \
        closed_loop s = fresh;                                         \
        long n = iters - done < N ? iters - done : N;                  \
        for (long i = 0; i < n; i++) {                                 \
            const sample *smp = &traj[i];                              \
            consume(smp);                                              \
            body                                                       \
        }                                                              \
        consume(&s);                                                   \
        done += n;                                                     \
    }                                                                  \
    return (now() - t0) * 1e9 / (double)iters;

static double time_controller(long iters) {
    REPLAY(input u; int e = update_paper(&s.c, &smp->x, smp->wr, &u); consume(&u); consume(&e);)
}

static double time_derivative(long iters) {
    REPLAY(state dx; derivative(&s.p, &smp->x, &smp->u, smp->wr, &dx); consume(&dx);)
}

static double time_rk4(long iters) {
    REPLAY(state x = smp->x; rk4(&s.p, &x, &smp->u, smp->wr, s.c.dt); consume(&x);)
}

static double time_tick(long iters) {
    REPLAY(int e = tick(&s, NULL); consume(&e);)
}

/* Figure 2 whole, 10 000 ticks from a fresh closed loop: ns per run. */
static double time_sim10(long iters) {
    double t0 = now();
    for (long i = 0; i < iters; i++) {
        closed_loop s = fig2();
        consume(&s);
        for (int k = 0; k < 10000; k++) if (tick(&s, NULL)) break;
        consume(&s);
    }
    return (now() - t0) * 1e9 / (double)iters;
}

/* Criterion-like: 1 s warm-up to size the batch, then 50 samples in ~3 s; the median. */
static double bench(double (*run)(long)) {
    long iters = 1;
    double t0 = now();
    while (now() - t0 < 1.0) { run(iters); iters *= 2; }
    double per = run(iters);
    long batch = (long)(3.0 / 50 * 1e9 / per);
    if (batch < 1) batch = 1;
    double s[50];
    for (int i = 0; i < 50; i++) s[i] = run(batch);
    qsort(s, 50, sizeof s[0], cmp);
    return 0.5 * (s[24] + s[25]);
}

static void print_final(const char *what, const char *name, const closed_loop *s) {
    const real *x = (const real *)&s->x;
    printf("final/%s/%s %ld", what, name, s->k);
    for (int i = 0; i < 12; i++) printf(" %.17g", (double)x[i]);
    printf(" %.17g", (double)s->omega_r);
    for (int i = 0; i < 10; i++) printf(" %.17g", (double)s->c.phi[i]);
    printf("\n");
}

int main(int argc, char **argv) {
    const char *name = sizeof(real) == 8 ? "f64" : "f32";
    closed_loop s = moving();
    for (int i = 0; i < N; i++)
        if (tick(&s, &traj[i])) { fprintf(stderr, "trajectory failed at %d\n", i); return 1; }
    closed_loop f = fig2();
    for (int k = 0; k < 10000; k++)
        if (tick(&f, NULL)) { fprintf(stderr, "figure 2 failed at tick %d\n", k); return 1; }
    if (argc == 2 && strcmp(argv[1], "final") == 0) {
        print_final("fig2", name, &f);
        print_final("moving", name, &s);
        return 0;
    }
    bool all = argc < 2;
    bool want[5] = {all, all, all, all, all};
    static const char *names[5] = {"controller", "derivative", "rk4_step", "tick", "sim_10s"};
    for (int a = 1; a < argc; a++) {
        int j = 0;
        while (j < 5 && strcmp(argv[a], names[j]) != 0) j++;
        if (j == 5) { fprintf(stderr, "unknown bench %s (controller derivative rk4_step tick sim_10s final)\n", argv[a]); return 2; }
        want[j] = true;
    }
    /* Sanity: figure 2's residual after 10 s (safb: about 0.05 % of 0.1 rad). */
    if (all) printf("c/fig2_residual/%s  %.3g %% of phi(0)\n", name, 100.0 * fabs((double)f.x.att[0]) / 0.1);
    if (want[0]) printf("c/controller/paper_update/%s  %.2f ns\n", name, bench(time_controller));
    if (want[1]) printf("c/model/derivative/%s  %.2f ns\n", name, bench(time_derivative));
    if (want[2]) printf("c/model/rk4_step/%s  %.2f ns\n", name, bench(time_rk4));
    if (want[3]) printf("c/closed_loop/tick/%s  %.2f ns\n", name, bench(time_tick));
    if (want[4]) printf("c/closed_loop/sim_10s/%s  %.4f ms\n", name, bench(time_sim10) * 1e-6);
    return 0;
}
