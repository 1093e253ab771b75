/* glide's compiled kernels: hot loops of the library in C, on the model of the native FMUs (glide_core.h, with
 * the species' tables in a generated glide_model.h). Each kernel performs the operations of its Python loop in
 * the same order (the build forbids contracting a * b + c into one fused operation), so both give the same
 * numbers; glidecore/kernels/__init__.py builds, caches and calls them. */
#include "glide_core.h"
#include "glide_dop853.h"

/* A state whose glide_k is exactly k (rho S / (2 m) in 1/m) and whose gravity is g: k = (k * 1 * 1 / (2 * 0.5)) / 1 */
static glide_state glide_kernel_state(int rescaled, double k, double g)
{
    glide_state s;
    memset(&s, 0, sizeof s);
    s.rescaled = rescaled;
    s.rho = k;
    s.chord = 1.0;
    s.area = 1.0;
    s.mass = 0.5;
    s.g = g;
    return s;
}

/* glidecore.analysis.pitch_history._Drive.run: classical RK4 over K steps h[i] with the stage pitches th1[i],
 * th2[i] (both middle stages) and th3[i] (rad), CL and CD held past the data range. y0: x, z, vx, vz.
 * Y (K + 1, 4): the states; V (4, 2, K): the stage velocities (vx, vz) of every step. */
void glide_drive_rk4(int rescaled, double k, double g, int K, const double *h, const double *th1,
                     const double *th2, const double *th3, const double *y0, double *Y, double *V)
{
    glide_state s = glide_kernel_state(rescaled, k, g);
    double x = y0[0], z = y0[1], vx = y0[2], vz = y0[3];
    int i;
    Y[0] = x; Y[1] = z; Y[2] = vx; Y[3] = vz;
    for (i = 0; i < K; i++) {
        double hh = h[i], h2 = 0.5 * hh, h6;
        double a1x, a1z, a2x, a2z, a3x, a3z, a4x, a4z, v2x, v2z, v3x, v3z, v4x, v4z;
        glide_accelerations(&s, vx, vz, th1[i], &a1x, &a1z);
        v2x = vx + h2 * a1x; v2z = vz + h2 * a1z;
        glide_accelerations(&s, v2x, v2z, th2[i], &a2x, &a2z);
        v3x = vx + h2 * a2x; v3z = vz + h2 * a2z;
        glide_accelerations(&s, v3x, v3z, th2[i], &a3x, &a3z);
        v4x = vx + hh * a3x; v4z = vz + hh * a3z;
        glide_accelerations(&s, v4x, v4z, th3[i], &a4x, &a4z);
        V[0 * K + i] = vx;  V[1 * K + i] = vz;  V[2 * K + i] = v2x; V[3 * K + i] = v2z;
        V[4 * K + i] = v3x; V[5 * K + i] = v3z; V[6 * K + i] = v4x; V[7 * K + i] = v4z;
        h6 = hh / 6.0;
        x += h6 * (vx + 2 * v2x + 2 * v3x + v4x);
        z += h6 * (vz + 2 * v2z + 2 * v3z + v4z);
        vx += h6 * (a1x + 2 * a2x + 2 * a3x + a4x);
        vz += h6 * (a1z + 2 * a2z + 2 * a3z + a4z);
        Y[4 * (i + 1) + 0] = x; Y[4 * (i + 1) + 1] = z; Y[4 * (i + 1) + 2] = vx; Y[4 * (i + 1) + 3] = vz;
    }
}

/* glidecore.analysis.orbits._flow's right-hand side (rescaled, eq 2.5-2.6, CL and CD continued past the data
 * range): y = (vx, vz, Phi (2 x 2, row major), w) -> (f, J Phi, J w + f_theta), with f the accelerations, J their
 * Jacobian d f / d(vx, vz) and f_theta = d f / d theta at pitch theta (rad), as
 * glidecore.runtime.system.cartesian_linearization. */
void glide_orbit_rhs(double pitch, const double *y, double *dy)
{
    double vx = y[0], vz = y[1], v = hypot(vx, vz), a = glide_gamma(vx, vz) + pitch, L, D;
    double Lp = glide_coefficient_derivative(0, 1, a), Dp = glide_coefficient_derivative(1, 1, a);
    double p, q, pp, qq, J00, J01, J10, J11;
    glide_clcd_extended(a, &L, &D);
    p = L * vz + D * vx;
    q = L * vx - D * vz;
    pp = Lp * vz + Dp * vx;
    qq = Lp * vx - Dp * vz;
    J00 = -(vx / v) * p - pp * vz / v - v * D;
    J01 = -(vz / v) * p + pp * vx / v - v * L;
    J10 = (vx / v) * q + qq * vz / v + v * L;
    J11 = (vz / v) * q - qq * vx / v - v * D;
    dy[0] = -v * p;
    dy[1] = v * q - 1.0;
    dy[2] = J00 * y[2] + J01 * y[4];
    dy[3] = J00 * y[3] + J01 * y[5];
    dy[4] = J10 * y[2] + J11 * y[4];
    dy[5] = J10 * y[3] + J11 * y[5];
    dy[6] = J00 * y[6] + J01 * y[7] + -v * pp;
    dy[7] = J10 * y[6] + J11 * y[7] + v * qq;
}

/* glidecore.integrate.rk4.ensemble: classical RK4 on m glides of eq 2.5-2.6 (rescaled), each with its pitch
 * theta[j] (rad), steps steps of h, CL and CD continued past the data range for trial stages. A glide stops where
 * its angle of attack leaves the data range (status 1) or where it comes within capture of one of its k targets
 * (tg: m x k x 2, NaN pads; status 2, target its index), checked at every step, in that order; status 0 runs to
 * the end. stop: the time it stopped (untouched otherwise). The states at the steps out_idx[0..n_out) go into
 * X, Z (n_out rows of ld values; column j; untouched after a glide stopped). vx, vz: the launch in, the last
 * state out. */
void glide_rk4_ensemble(int m, const double *theta, double *vx, double *vz, int steps, double h, int n_out,
                        const long long *out_idx, int k, const double *tg, double capture, double *X, double *Z,
                        long long ld,
                        int *status, long long *target, double *stop)
{
    glide_state s = glide_kernel_state(1, 1.0, 1.0);
    int j;
    for (j = 0; j < m; j++) {
        double x = vx[j], z = vz[j], th = theta[j];
        int step, k_out = 0, active = 1;
        for (step = 0; step <= steps; step++) {
            if (step > 0) {  /* one RK4 step */
                double a1x, a1z, a2x, a2z, a3x, a3z, a4x, a4z;
                glide_accelerations_at(&s, x, z, th, 1, &a1x, &a1z);
                glide_accelerations_at(&s, x + 0.5 * h * a1x, z + 0.5 * h * a1z, th, 1, &a2x, &a2z);
                glide_accelerations_at(&s, x + 0.5 * h * a2x, z + 0.5 * h * a2z, th, 1, &a3x, &a3z);
                glide_accelerations_at(&s, x + h * a3x, z + h * a3z, th, 1, &a4x, &a4z);
                x = x + h / 6 * (a1x + 2 * a2x + 2 * a3x + a4x);
                z = z + h / 6 * (a1z + 2 * a2z + 2 * a3z + a4z);
            }
            {   /* the checks after the step (and at the launch) */
                int i;
                double alpha = glide_gamma(x, z) + th;
                if (glide_range_margin(alpha) < 0.0) {
                    status[j] = 1;
                    stop[j] = step * h;
                    active = 0;
                }
                for (i = 0; active && i < k; i++) {
                    double dx = x - tg[(j * k + i) * 2], dz = z - tg[(j * k + i) * 2 + 1];
                    if (hypot(dx, dz) < capture) {
                        status[j] = 2;
                        target[j] = i;
                        stop[j] = step * h;
                        active = 0;
                    }
                }
            }
            if (k_out < n_out && out_idx[k_out] == step) {
                X[k_out * ld + j] = x;
                Z[k_out * ld + j] = z;
                k_out++;
            }
            if (!active) break;
        }
        vx[j] = x;
        vz[j] = z;
    }
}

/* --- DOP853 on many glides: glidecore.integrate.dop853.solve_many, copy by copy ---------------------------------
 * glidecore.integrate.dop853.solve_glides's problems: eq 2.5-2.6 (rescaled, CL and CD continued past the data
 * range) on the state (vx, vz) at a pitch (mode 0), (vx, vz, pitch) with the pitch riding along (mode 1), or
 * (vx, vz, direction) at a pitch with the direction of time riding along (mode 2, y' = direction * f). A copy
 * stops where its margin becomes negative: min(data-range margin (rad), box margin, and for a forward copy the
 * distance to the nearest target less capture). The tableau, the factors and the constants of the location are
 * the Python module's (glide_dop853.h, generated); each function is the numpy function of the same name in
 * dop853.py, per copy, with the same operations in the same order (np.minimum and np.maximum keep NaN: dp8_min,
 * dp8_max). The same step (dp8_step) also drives the orbit flow (mode 3, 8 components: glide_orbit_rhs; see
 * glide_dop853_orbit below), with solve_ivp's controller instead of solve_many's. */
#define DP8_D 8          /* components at most (the orbit flow's 8) */
#define DP8_K (DOP853_STAGES + 1)
/* consecutive rejected steps after which a copy stops (status 2): never reached with finite numbers, whose step
 * falls below DOP853_TINY_STEP units of t first; a guard against a loop without end */
#define DP8_MAX_REJECTED 100000

typedef struct {
    glide_state s;
    int mode, d;         /* the layout; components (2 or 3; 8 in mode 3) */
    double pitch;        /* rad (modes 0, 2 and 3) */
    const double *box;   /* vx_min, vx_max, vz_min, vz_max, or NULL */
    int k;               /* targets: tg[2 i], tg[2 i + 1] (vx, vz), i < k */
    const double *tg;
    double capture;
} dp8_copy;

static double dp8_min(double a, double b) { return (a != a || b != b) ? a + b : (a < b ? a : b); }
static double dp8_max(double a, double b) { return (a != a || b != b) ? a + b : (a > b ? a : b); }

/* the right-hand side (glide_accelerations_at, extended) */
static void dp8_fun(const dp8_copy *c, const double *y, double *f)
{
    if (c->mode == 3) {  /* the orbit solver's variational system */
        glide_orbit_rhs(c->pitch, y, f);
        return;
    }
    glide_accelerations_at(&c->s, y[0], y[1], c->mode == 1 ? y[2] : c->pitch, 1, &f[0], &f[1]);
    if (c->mode == 2) {
        f[0] = f[0] * y[2];
        f[1] = f[1] * y[2];
    }
    if (c->d == 3) f[2] = 0.0;
}

/* stops.velocity_margin (glide_range_margin: runtime.system.range_margin's rule), with the targets */
static double dp8_margin(const dp8_copy *c, const double *y)
{
    double m = glide_range_margin(glide_gamma(y[0], y[1]) + (c->mode == 1 ? y[2] : c->pitch));
    if (c->box) {
        const double *b = c->box;
        m = dp8_min(m, dp8_min(dp8_min(y[0] - b[0], b[1] - y[0]), dp8_min(y[1] - b[2], b[3] - y[1])));
    }
    if (c->k > 0 && (c->mode != 2 || y[2] > 0)) {
        double near = hypot(y[0] - c->tg[0], y[1] - c->tg[1]);
        int i;
        for (i = 1; i < c->k; i++) near = dp8_min(near, hypot(y[0] - c->tg[2 * i], y[1] - c->tg[2 * i + 1]));
        m = dp8_min(m, near - c->capture);
    }
    return m;
}

/* step: one DOP853 step of length h from y with f(y) = f; K[DOP853_STAGES] = f(y_new) */
static void dp8_step(const dp8_copy *c, const double *y, const double *f, double h, double K[DP8_K][DP8_D],
                     double *y_new)
{
    double tmp[DP8_D];
    int s, i, j, d = c->d;
    for (j = 0; j < d; j++) K[0][j] = f[j];
    for (s = 1; s < DOP853_STAGES; s++) {
        for (j = 0; j < d; j++) {
            double acc = 0.0;
            for (i = 0; i < s; i++) acc += dop853_a[s * DOP853_STAGES + i] * K[i][j];
            tmp[j] = y[j] + acc * h;
        }
        dp8_fun(c, tmp, K[s]);
    }
    for (j = 0; j < d; j++) {
        double acc = 0.0;
        for (i = 0; i < DOP853_STAGES; i++) acc += dop853_b[i] * K[i][j];
        y_new[j] = y[j] + h * acc;
    }
    dp8_fun(c, y_new, K[DOP853_STAGES]);
}

/* error_norm: scipy's DOP853 error estimate; ivp: as DOP853._estimate_error_norm writes it (the norms squared,
 * 0 only when both are 0, so that NaN rejects the step), else as solve_many (0 where the denominator is not > 0) */
static double dp8_error(double K[DP8_K][DP8_D], double h, const double *scale, int d, int ivp)
{
    double e5 = 0.0, e3 = 0.0, denom;
    int i, j;
    for (j = 0; j < d; j++) {
        double s5 = 0.0, s3 = 0.0, r5, r3;
        for (i = 0; i < DP8_K; i++) {
            s5 += dop853_e5[i] * K[i][j];
            s3 += dop853_e3[i] * K[i][j];
        }
        r5 = s5 / scale[j];
        r3 = s3 / scale[j];
        e5 += r5 * r5;
        e3 += r3 * r3;
    }
    if (ivp) {  /* np.linalg.norm(err) ** 2 */
        double n5 = sqrt(e5), n3 = sqrt(e3);
        e5 = n5 * n5;
        e3 = n3 * n3;
        if (e5 == 0 && e3 == 0) return 0.0;
        return fabs(h) * e5 / sqrt((e5 + 0.01 * e3) * d);
    }
    denom = e5 + 0.01 * e3;
    if (!(denom > 0)) return 0.0;
    return fabs(h) * e5 / sqrt(denom * d);
}

/* initial_step: scipy's select_initial_step (its constants); ivp: its norms as scipy's norm writes them
 * (|x| / sqrt(n)), else as solve_many's (sqrt(mean(x^2))) */
static double dp8_initial_step(const dp8_copy *c, const double *y0, const double *f0, double interval, double rtol,
                               double atol, int ivp)
{
    /* (y1 zeroed for the compiler, which cannot see that only d components are read) */
    double scale[DP8_D], y1[DP8_D] = {0.0}, f1[DP8_D], q, d0 = 0.0, d1 = 0.0, d2 = 0.0, h0, h1;
    int j, d = c->d;
    for (j = 0; j < d; j++) scale[j] = atol + fabs(y0[j]) * rtol;
    for (j = 0; j < d; j++) { q = y0[j] / scale[j]; d0 += q * q; }
    for (j = 0; j < d; j++) { q = f0[j] / scale[j]; d1 += q * q; }
    d0 = ivp ? sqrt(d0) / sqrt((double)d) : sqrt(d0 / d);
    d1 = ivp ? sqrt(d1) / sqrt((double)d) : sqrt(d1 / d);
    h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / (d1 > 0 ? d1 : 1.0);
    h0 = dp8_min(h0, interval);
    for (j = 0; j < d; j++) y1[j] = y0[j] + h0 * f0[j];
    dp8_fun(c, y1, f1);
    for (j = 0; j < d; j++) { q = (f1[j] - f0[j]) / scale[j]; d2 += q * q; }
    d2 = (ivp ? sqrt(d2) / sqrt((double)d) : sqrt(d2 / d)) / h0;
    if (d1 <= 1e-15 && d2 <= 1e-15) h1 = dp8_max(1e-6, h0 * 1e-3);
    else h1 = pow(0.01 / dp8_max(dp8_max(d1, d2), 1e-300), 1.0 / 8.0);
    return dp8_min(dp8_min(100 * h0, h1), interval);
}

/* the margin along the step from (y, f) of length h that ended at (y_end, f_end): on its cubic Hermite (real = 0)
 * or at the end of a fresh step of length s (real = 1; the state there is kept in best_y, best_f when the margin is
 * negative) */
typedef struct {
    const dp8_copy *c;
    const double *y, *f, *y_end, *f_end;
    double h;
    int real;
    double best_y[DP8_D], best_f[DP8_D];
} dp8_line;

static double dp8_line_margin(dp8_line *L, double s)
{
    double p[DP8_D], K[DP8_K][DP8_D], g;
    int j, d = L->c->d;
    if (!L->real) {
        double h = L->h, u = s / h, u2 = u * u, u3 = pow(u, 3.0);
        double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
        for (j = 0; j < d; j++) p[j] = h00 * L->y[j] + h10 * h * L->f[j] + h01 * L->y_end[j] + h11 * h * L->f_end[j];
        return dp8_margin(L->c, p);
    }
    dp8_step(L->c, L->y, L->f, s, K, p);
    g = dp8_margin(L->c, p);
    if (g < 0) {
        for (j = 0; j < d; j++) { L->best_y[j] = p[j]; L->best_f[j] = K[DOP853_STAGES][j]; }
    }
    return g;
}

/* _illinois on [lo, hi] with g(lo) >= 0 > g(hi): returns hi, *lo_out = lo */
static double dp8_illinois(dp8_line *L, double lo, double hi, double g_lo, double g_hi, double tol, int iterations,
                           double g_tol, double *lo_out)
{
    int side = 0, it;
    for (it = 0; it < iterations; it++) {
        double s, gs;
        if (!(hi - lo > tol && fabs(g_hi) > g_tol)) break;
        s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
        if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);  /* clipped to the bracket, on its ends, or not finite */
        gs = dp8_line_margin(L, s);
        if (gs < 0) {
            if (side == -1) g_lo = 0.5 * g_lo;
            g_hi = gs;
            hi = s;
            side = -1;
        } else {
            g_lo = gs;
            if (side == 1) g_hi = 0.5 * g_hi;
            lo = s;
            side = 1;
        }
    }
    *lo_out = lo;
    return hi;
}

/* _locate: the first zero of the margin along the step from (t, y, f) of length h that ended outside at
 * (y_end, f_end); the state there into y_out, f_out; returns its time */
static double dp8_locate(const dp8_copy *c, double t, const double *y, const double *f, double h,
                         const double *y_end, const double *f_end, double *y_out, double *f_out)
{
    dp8_line L;
    double m0 = dp8_margin(c, y), m1 = dp8_margin(c, y_end), lo, hi, guess, a = 0.0, b = h, ga = m0, gb = m1;
    int r, j, d = c->d;
    L.c = c; L.y = y; L.f = f; L.y_end = y_end; L.f_end = f_end; L.h = h; L.real = 0;
    hi = dp8_illinois(&L, 0.0, h, m0, m1, DOP853_HERMITE_TOL * h, DOP853_HERMITE_ITERATIONS, 0.0, &lo);
    guess = 0.5 * (lo + hi);
    for (j = 0; j < d; j++) { L.best_y[j] = y_end[j]; L.best_f[j] = f_end[j]; }
    /* a narrow bracket around the estimate, widened until the real solution changes sign across it */
    for (r = 0; r < DOP853_N_WIDEN; r++) {
        double aa = dp8_max(guess - dop853_widen[r] * h, 0.0), bb = dp8_min(guess + dop853_widen[r] * h, h);
        double ya[DP8_D], yb[DP8_D], K[DP8_K][DP8_D], ga_, gb_;
        dp8_step(c, y, f, aa, K, ya);
        ga_ = dp8_margin(c, ya);
        dp8_step(c, y, f, bb, K, yb);
        gb_ = dp8_margin(c, yb);
        if (ga_ >= 0 && gb_ < 0) {
            a = aa; ga = ga_; b = bb; gb = gb_;
            for (j = 0; j < d; j++) { L.best_y[j] = yb[j]; L.best_f[j] = K[DOP853_STAGES][j]; }
            break;
        }
    }
    L.real = 1;
    hi = dp8_illinois(&L, a, b, ga, gb, DOP853_LOCATE_TOL, DOP853_LOCATE_ITERATIONS, DOP853_LOCATE_G_TOL, &lo);
    for (j = 0; j < d; j++) { y_out[j] = L.best_y[j]; f_out[j] = L.best_f[j]; }
    return t + hi;
}

/* solve_many's loop for one copy from y0 over [0, t_end]: the accepted times, states and derivatives into T, Y, F
 * (rows of d values; at most max_steps + 1 rows); returns the status: 0 time limit, 1 margin, 2 step limit */
static int dp8_glide(const dp8_copy *c, const double *y0, double t_end, double rtol, double atol, int max_steps,
                     double *T, double *Y, double *F, long long *rows, double *t_out, long long *steps_out)
{
    double t = 0.0, y[DP8_D], f[DP8_D], y_new[DP8_D], scale[DP8_D], K[DP8_K][DP8_D], h;
    long long n = 0, steps = 0, rejections = 0;
    int d = c->d, j, status = 0, active = 1, rejected = 0;
    for (j = 0; j < d; j++) y[j] = y0[j];
    dp8_fun(c, y, f);
    h = dp8_initial_step(c, y, f, t_end, rtol, atol, 0);
    T[0] = t;
    for (j = 0; j < d; j++) { Y[j] = y[j]; F[j] = f[j]; }
    n = 1;
    if (dp8_margin(c, y) < 0) { status = 1; active = 0; }
    while (active) {
        double h_try = dp8_min(h, t_end - t), err, power, grow, shrink;
        int last = h_try >= t_end - t, ok;
        dp8_step(c, y, f, h_try, K, y_new);
        for (j = 0; j < d; j++) scale[j] = atol + dp8_max(fabs(y[j]), fabs(y_new[j])) * rtol;
        err = dp8_error(K, h_try, scale, d, 0);
        ok = err < 1;
        power = pow(err, DOP853_EXPONENT);
        grow = err == 0 ? DOP853_MAX_FACTOR : dp8_min(DOP853_MAX_FACTOR, DOP853_SAFETY * power);
        shrink = dp8_max(DOP853_MIN_FACTOR, DOP853_SAFETY * power);
        if (rejected) grow = dp8_min(1.0, grow);
        h = ok ? h_try * grow : h_try * shrink;
        rejected = !ok;
        if (ok) {
            rejections = 0;
            if (dp8_margin(c, y_new) < 0) {  /* crossed: located on fresh steps from the start of this one */
                double yc[DP8_D], fc[DP8_D];
                t = dp8_locate(c, t, y, f, h_try, y_new, K[DOP853_STAGES], yc, fc);
                for (j = 0; j < d; j++) { y[j] = yc[j]; f[j] = fc[j]; }
                status = 1;
                active = 0;
            } else {
                t = last ? t_end : t + h_try;
                for (j = 0; j < d; j++) { y[j] = y_new[j]; f[j] = K[DOP853_STAGES][j]; }
            }
            steps++;
            T[n] = t;
            for (j = 0; j < d; j++) { Y[n * d + j] = y[j]; F[n * d + j] = f[j]; }
            n++;
            if (active && last) active = 0;
            else if (active && steps >= max_steps) { status = 2; active = 0; }
        } else if (++rejections >= DP8_MAX_REJECTED) {
            status = 2;
            active = 0;
        }
        if (active && h < DOP853_TINY_STEP * fabs(nextafter(t, HUGE_VAL) - t)) { status = 2; active = 0; }
    }
    *rows = n;
    *t_out = t;
    *steps_out = steps;
    return status;
}

/* glidecore.kernels.dop853_glides: copies first, first + 1, ... of n (y0: n rows of d values; pitch: n, rad;
 * tg: n x k x 2 or NULL; box: 4 or NULL), each integrated by dp8_glide into the next rows of T (cap rows), Y and F
 * (cap x d), while at least max_steps + 2 rows are left; rows, status, t_out, steps: per copy. Returns the copy
 * to start from in the next call (n when all are done). */
int glide_dop853_glides(int n, int first, int mode, int d, const double *y0, const double *pitch, double t_end,
                        double rtol, double atol, int max_steps, const double *box, int k, const double *tg,
                        double capture, long long cap, double *T, double *Y, double *F, long long *rows, int *status,
                        double *t_out, long long *steps)
{
    dp8_copy c;
    long long used = 0;
    int j;
    memset(&c, 0, sizeof c);
    c.s = glide_kernel_state(1, 1.0, 1.0);
    c.mode = mode;
    c.d = d;
    c.box = box;
    c.k = tg ? k : 0;
    c.capture = capture;
    if (d < 2 || d > 3 || mode < 0 || mode > 2 || max_steps < 0) return first;  /* (mode 3 is the orbit flow's) */
    for (j = first; j < n; j++) {
        if (cap - used < (long long)max_steps + 2) break;
        c.pitch = pitch[j];
        c.tg = c.k ? tg + (long long)j * k * 2 : NULL;
        status[j] = dp8_glide(&c, y0 + (long long)j * d, t_end, rtol, atol, max_steps, T + used, Y + used * d,
                              F + used * d, &rows[j], &t_out[j], &steps[j]);
        used += rows[j];
    }
    return j;
}

/* --- the orbit flow: solve_ivp(method="DOP853") on the orbit solver's variational system -------------------------
 * glidecore.analysis.orbits._flow in C: the 8 components y = (vx, vz, Phi (row major), w) of glide_orbit_rhs at
 * pitch (rad) from y0 over [0, T] (T > 0), by the DOP853 step above (dp8_step, mode 3) with the controller of
 * scipy's RungeKutta._step_impl (its smallest step 10 ulp of t, to which a smaller step is raised and below which
 * it fails; the step h = (t + h) - t, cut to end exactly at T; the factors as Python's min and max give them) and
 * the event of solve_ivp's loop: the stray margin min(range margin + margin, v - v_min, v_max - v) (Python's min,
 * orbits._flow's rule) checked at the end of every accepted step, and a terminal event where it changes sign
 * (solve_ivp's find_active_events with direction 0: g <= 0 <= g_new or g >= 0 >= g_new) -- solve_ivp then locates
 * the root on its dense output; here the flow only stops. y_out: the last state (at T when status 0); steps_out:
 * accepted steps. Returns 0 at T, 1 the stray event, 2 the step fell below the smallest (solve_ivp's failure),
 * 3 max_steps accepted steps without reaching T (a guard: solve_ivp has none; diverged too). */
static double dp8_stray(const dp8_copy *c, const double *y, double margin, double v_min, double v_max)
{
    double v = hypot(y[0], y[1]), m = glide_range_margin(glide_gamma(y[0], y[1]) + c->pitch) + margin;
    if (v - v_min < m) m = v - v_min;
    if (v_max - v < m) m = v_max - v;
    return m;
}

int glide_dop853_orbit(double pitch, const double *y0, double T, double rtol, double atol, double margin,
                       double v_min, double v_max, long long max_steps, double *y_out, long long *steps_out)
{
    dp8_copy c;
    double t = 0.0, y[DP8_D], f[DP8_D], y_new[DP8_D], scale[DP8_D], K[DP8_K][DP8_D], h_abs, g, g_new;
    long long steps = 0;
    int j, d = 8, status = -1;
    memset(&c, 0, sizeof c);
    c.s = glide_kernel_state(1, 1.0, 1.0);
    c.mode = 3;
    c.d = d;
    c.pitch = pitch;
    for (j = 0; j < d; j++) y[j] = y0[j];
    dp8_fun(&c, y, f);
    h_abs = dp8_initial_step(&c, y, f, T, rtol, atol, 1);
    g = dp8_stray(&c, y, margin, v_min, v_max);
    while (status < 0) {
        double min_step = 10 * fabs(nextafter(t, HUGE_VAL) - t), t_new = t, h, err, factor;
        int accepted = 0, rejected = 0;
        if (h_abs < min_step) h_abs = min_step;
        while (!accepted) {
            if (h_abs < min_step) { status = 2; break; }
            t_new = t + h_abs;
            if (t_new - T > 0) t_new = T;
            h = t_new - t;
            h_abs = fabs(h);
            dp8_step(&c, y, f, h, K, y_new);
            for (j = 0; j < d; j++) scale[j] = atol + dp8_max(fabs(y[j]), fabs(y_new[j])) * rtol;
            err = dp8_error(K, h, scale, d, 1);
            if (err < 1) {
                if (err == 0) factor = DOP853_MAX_FACTOR;
                else {
                    factor = DOP853_SAFETY * pow(err, DOP853_EXPONENT);
                    if (!(factor < DOP853_MAX_FACTOR)) factor = DOP853_MAX_FACTOR;  /* min(MAX_FACTOR, x) */
                }
                if (rejected && !(factor < 1)) factor = 1;                         /* min(1, factor) */
                h_abs *= factor;
                accepted = 1;
            } else {
                factor = DOP853_SAFETY * pow(err, DOP853_EXPONENT);
                h_abs *= factor > DOP853_MIN_FACTOR ? factor : DOP853_MIN_FACTOR;  /* max(MIN_FACTOR, x) */
                rejected = 1;
            }
        }
        if (!accepted) break;
        t = t_new;
        for (j = 0; j < d; j++) { y[j] = y_new[j]; f[j] = K[DOP853_STAGES][j]; }
        steps++;
        g_new = dp8_stray(&c, y, margin, v_min, v_max);
        if ((g <= 0 && g_new >= 0) || (g >= 0 && g_new <= 0)) status = 1;
        else if (t - T >= 0) status = 0;
        else if (steps >= max_steps) status = 3;
        g = g_new;
    }
    for (j = 0; j < d; j++) y_out[j] = y[j];
    *steps_out = steps;
    return status;
}
