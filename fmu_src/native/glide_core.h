/* glide's model in C: coefficient tables, equations of motion, a Dormand-Prince 5(4) step with one
 * terminal event, and the FMU behaviour (ground, data range, parameter checks) of glidecore/runtime/core.py.
 *
 * It mirrors glidecore/runtime/stepping.py and glidecore/runtime/core.py operation for operation (the same tableau, error
 * norm, step-size rule, dense output and event location, the same order of floating-point operations), so
 * that the native FMU and the Python FMU give the same numbers. C99, libc and libm only; every function is static
 * and nothing global is mutable: each FMU instance owns a glide_state.
 *
 * The species' tables (breakpoints and coefficients of CL and CD, the data range, the defaults) are a glide_tables,
 * reached from a state by GLIDE_TAB(s). Two ways to have them:
 *   - the native FMU (glide_model.h defines GLIDE_RUNTIME_TABLES): one binary for every species, which reads the
 *     tables at instantiation from the FMU's resources (glide_tables.h checks them); each state points at its
 *     instance's tables;
 *   - the compiled kernels (glidecore/kernels/): glide_model.h, generated per species, holds the tables as C
 *     arrays and macros (GLIDE_LIFT_N, glide_lift_breaks, ...), gathered here into glide_builtin_tables, and the
 *     functions without a state (glide_clcd, glide_range_margin, ...) use those.
 * Both give the same numbers: the same doubles, the same operations.
 *
 * Units: SI (s, m, m/s, kg, N, rad), or the paper's rescaled units when rescaled != 0.
 */
#ifndef GLIDE_CORE_H
#define GLIDE_CORE_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "glide_model.h"

#define GLIDE_RTOL 1e-10
#define GLIDE_ATOL 1e-12
#define GLIDE_PITCH_LIMIT 1.5707963267948966 /* pi / 2 */
/* the largest communication step of one doStep (s, or rescaled time): the integrator's steps settle at a size
 * set by rounding in a steady glide, so the work of a step grows with h (1e4: about 16,500 integrator steps);
 * runtime/core.py's MAX_STEP says the same */
#define GLIDE_MAX_STEP 1e4

/* a species' tables: CL and CD as n pieces of k coefficients each (highest power first) on n + 1 breakpoints
 * (rad), the data range [alpha_min, alpha_max] (rad; +-HUGE_VAL unbounded), and the FMU's defaults */
typedef struct {
    int lift_n, lift_k, drag_n, drag_k;
    const double *lift_breaks, *lift_coeffs, *drag_breaks, *drag_coeffs;
    double alpha_min, alpha_max;
    int has_physical, def_rescaled, def_strict;
    double def_mass, def_area, def_chord, def_rho, def_g, def_x0, def_z0, def_vx0, def_vz0;
} glide_tables;

/* the largest number of coefficients of a piece (glide_coefficient_derivative's scratch row) */
#define GLIDE_MAX_K 64

typedef struct {
    double time, x, z, vx, vz, pitch;
    double mass, area, chord, rho, g, x0, z0, vx0, vz0;
    double landing_time, h;
    int rescaled, strict, landed, warned;
#ifdef GLIDE_RUNTIME_TABLES
    const glide_tables *tab;  /* the instance's tables (never part of an FMU state: set again when one is restored) */
#endif
} glide_state;

#ifdef GLIDE_RUNTIME_TABLES
#define GLIDE_TAB(s) ((s)->tab)
#else
static const glide_tables glide_builtin_tables = {
    GLIDE_LIFT_N, GLIDE_LIFT_K, GLIDE_DRAG_N, GLIDE_DRAG_K,
    glide_lift_breaks, glide_lift_coeffs, glide_drag_breaks, glide_drag_coeffs,
    GLIDE_ALPHA_MIN, GLIDE_ALPHA_MAX,
    GLIDE_HAS_PHYSICAL, GLIDE_DEF_RESCALED, GLIDE_DEF_STRICT,
    GLIDE_DEF_MASS, GLIDE_DEF_AREA, GLIDE_DEF_CHORD, GLIDE_DEF_RHO, GLIDE_DEF_G, GLIDE_DEF_X0, GLIDE_DEF_Z0,
    GLIDE_DEF_VX0, GLIDE_DEF_VZ0};
#define GLIDE_TAB(s) ((void)(s), &glide_builtin_tables)
#endif

/* a message for the master's logger: level 0 warning, 1 error */
typedef void (*glide_log_fn)(void *ctx, int level, const char *message);

/* --- coefficient tables ------------------------------------------------------------------------------ */
static double glide_piecewise(const double *breaks, const double *coeffs, int n, int k, double a)
{
    /* the piece i with breaks[i] <= a < breaks[i + 1] (Python's bisect_right - 1), clamped to [0, n - 1] */
    int lo = 0, hi = n + 1, i, j;
    double x, s = 0.0;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (a < breaks[mid]) hi = mid; else lo = mid + 1;
    }
    i = lo - 1;
    if (i < 0) i = 0;
    if (i > n - 1) i = n - 1;
    x = a - breaks[i];
    for (j = 0; j < k; j++) s = s * x + coeffs[i * k + j];
    return s;
}

/* CL and CD at angle of attack a (rad), held at the nearest end of the data range outside it */
static void glide_clcd_t(const glide_tables *t, double a, double *cl, double *cd)
{
    if (a < t->alpha_min) a = t->alpha_min; else if (a > t->alpha_max) a = t->alpha_max;
    *cl = glide_piecewise(t->lift_breaks, t->lift_coeffs, t->lift_n, t->lift_k, a);
    *cd = glide_piecewise(t->drag_breaks, t->drag_coeffs, t->drag_n, t->drag_k, a);
}

/* CL and CD at a with the end pieces continued past the data range (the library's outside='extend', which its
 * integrators use for trial stages just past an edge; glidecore/kernels/kernel.c) */
static void glide_clcd_extended_t(const glide_tables *t, double a, double *cl, double *cd)
{
    *cl = glide_piecewise(t->lift_breaks, t->lift_coeffs, t->lift_n, t->lift_k, a);
    *cd = glide_piecewise(t->drag_breaks, t->drag_coeffs, t->drag_n, t->drag_k, a);
}

/* the derivative of order nu (0..3) of CL (which = 0) or CD (which = 1) at a, extending the end pieces */
static double glide_coefficient_derivative_t(const glide_tables *t, int which, int nu, double a)
{
    const double *b = which ? t->drag_breaks : t->lift_breaks;
    const double *c = which ? t->drag_coeffs : t->lift_coeffs;
    int n = which ? t->drag_n : t->lift_n, k = which ? t->drag_k : t->lift_k;
    double tmp[GLIDE_MAX_K];
    int i, j, m, kk = k;
    if (k > GLIDE_MAX_K || nu < 0) return NAN;
    {   /* the piece, as in glide_piecewise */
        int lo = 0, hi = n + 1;
        while (lo < hi) { int mid = (lo + hi) / 2; if (a < b[mid]) hi = mid; else lo = mid + 1; }
        i = lo - 1; if (i < 0) i = 0; if (i > n - 1) i = n - 1;
    }
    for (j = 0; j < k; j++) tmp[j] = c[i * k + j];
    for (m = 0; m < nu; m++) {  /* differentiate the row, highest power first */
        if (kk <= 1) return 0.0;
        for (j = 0; j < kk - 1; j++) tmp[j] = tmp[j] * (double)(kk - 1 - j);
        kk--;
    }
    {
        double x = a - b[i], s = 0.0;
        for (j = 0; j < kk; j++) s = s * x + tmp[j];
        return s;
    }
}

static double glide_gamma(double vx, double vz) { return -atan2(vz, vx) + 0.0; }

/* --- equations of motion (eq 2.3-2.4 in SI units, eq 2.5-2.6 rescaled) ------------------------------- */
static double glide_k(const glide_state *s)
{
    double eps;
    if (s->rescaled) return 1.0;
    eps = s->rho * s->chord * s->area / (2.0 * s->mass);
    return eps / s->chord;
}

static double glide_gravity(const glide_state *s) { return s->rescaled ? 1.0 : s->g; }

/* the accelerations, CL and CD held past the data range (the FMUs) or, with extend, continued (the kernels) */
static void glide_accelerations_at(const glide_state *s, double vx, double vz, double pitch, int extend, double *ax,
                                   double *az)
{
    double cl, cd;
    if (s->rescaled) {
        double v = hypot(vx, vz);
        if (extend) glide_clcd_extended_t(GLIDE_TAB(s), glide_gamma(vx, vz) + pitch, &cl, &cd);
        else glide_clcd_t(GLIDE_TAB(s), glide_gamma(vx, vz) + pitch, &cl, &cd);
        *ax = -v * (cl * vz + cd * vx);
        *az = v * (cl * vx - cd * vz) - 1.0;
    } else {
        double k = glide_k(s), v2 = vx * vx + vz * vz, gam = glide_gamma(vx, vz);
        if (extend) glide_clcd_extended_t(GLIDE_TAB(s), gam + pitch, &cl, &cd);
        else glide_clcd_t(GLIDE_TAB(s), gam + pitch, &cl, &cd);
        *ax = k * v2 * (cl * sin(gam) - cd * cos(gam));
        *az = k * v2 * (cl * cos(gam) + cd * sin(gam)) - s->g;
    }
}

static void glide_accelerations(const glide_state *s, double vx, double vz, double pitch, double *ax, double *az)
{
    glide_accelerations_at(s, vx, vz, pitch, 0, ax, az);
}

static void glide_rhs(const glide_state *s, double pitch, const double *y, double *f)
{
    f[0] = y[2];
    f[1] = y[3];
    glide_accelerations(s, y[2], y[3], pitch, &f[2], &f[3]);
}

/* --- checks ------------------------------------------------------------------------------------------ */
static int glide_finite_positive(double v) { return v > 0.0 && v < HUGE_VAL; }
static int glide_finite(double v) { return v > -HUGE_VAL && v < HUGE_VAL; }

static int glide_valid(const glide_state *s)
{
    return (s->rescaled || (glide_finite_positive(s->mass) && glide_finite_positive(s->area)
                            && glide_finite_positive(s->chord) && glide_finite_positive(s->rho)
                            && glide_finite_positive(s->g)))
        && glide_finite(s->x0) && glide_finite(s->z0) && glide_finite(s->vx0) && glide_finite(s->vz0)
        && -GLIDE_PITCH_LIMIT <= s->pitch && s->pitch <= GLIDE_PITCH_LIMIT;
}

/* what is wrong with the parameters and the input, written into msg (empty when nothing is) */
static void glide_problems(const glide_state *s, char *msg, size_t size)
{
    static const char *names[5] = {"mass", "area", "chord", "rho", "g"};
    static const char *units[5] = {"kg", "m2", "m", "kg/m3", "m/s2"};
    const double phys[5] = {s->mass, s->area, s->chord, s->rho, s->g};
    const char *init_names[4] = {"x0", "z0", "vx0", "vz0"};
    const double init[4] = {s->x0, s->z0, s->vx0, s->vz0};
    size_t used = 0;
    int i;
    msg[0] = '\0';
#define GLIDE_ADD(...) do { if (used < size) { int w = snprintf(msg + used, size - used, __VA_ARGS__); \
                                               if (w > 0) used += (size_t)w; } } while (0)
    if (!s->rescaled)
        for (i = 0; i < 5; i++)
            if (!glide_finite_positive(phys[i]))
                GLIDE_ADD("%sparameter %s = %g %s must be finite and positive%s", used ? "; " : "", names[i], phys[i],
                          units[i], GLIDE_TAB(s)->has_physical ? "" : "; this species has no physical sizes in glide's data: "
                          "set mass, area and chord, or run with rescaled = true");
    for (i = 0; i < 4; i++)
        if (!glide_finite(init[i])) GLIDE_ADD("%sparameter %s = %g must be finite", used ? "; " : "", init_names[i], init[i]);
    if (!glide_finite(s->pitch))
        GLIDE_ADD("%sinput pitch = %g rad is not finite", used ? "; " : "", s->pitch);
    else if (fabs(s->pitch) > GLIDE_PITCH_LIMIT)
        GLIDE_ADD("%sinput pitch = %g rad (%g deg) is beyond +-90 deg", used ? "; " : "", s->pitch,
                  s->pitch * 57.29577951308232);
#undef GLIDE_ADD
}

static double glide_range_margin_t(const glide_tables *t, double alpha)
{
    double a = alpha - t->alpha_min, b = t->alpha_max - alpha;
    return a < b ? a : b;
}

#ifndef GLIDE_RUNTIME_TABLES
/* the compiled kernels' calls, on the tables of glide_model.h */
static void glide_clcd(double a, double *cl, double *cd) { glide_clcd_t(&glide_builtin_tables, a, cl, cd); }
static void glide_clcd_extended(double a, double *cl, double *cd)
{
    glide_clcd_extended_t(&glide_builtin_tables, a, cl, cd);
}
static double glide_coefficient_derivative(int which, int nu, double a)
{
    return glide_coefficient_derivative_t(&glide_builtin_tables, which, nu, a);
}
static double glide_range_margin(double alpha) { return glide_range_margin_t(&glide_builtin_tables, alpha); }
#endif

static int glide_in_range(const glide_state *s)
{
    return glide_range_margin_t(GLIDE_TAB(s), glide_gamma(s->vx, s->vz) + s->pitch) >= 0.0;
}

/* warn once outside the data range (0), or, strict, an error (1 with the message in msg) */
static int glide_note_range(glide_state *s, glide_log_fn log, void *ctx, char *msg, size_t size)
{
    double alpha;
    char text[400];
    if (glide_in_range(s)) return 0;
    alpha = (glide_gamma(s->vx, s->vz) + s->pitch) * 57.29577951308232;
    snprintf(text, sizeof text, "angle of attack %.4g deg at t = %.6g is outside the data range [%.4g, %.4g] deg of "
             "the coefficients", alpha, s->time, GLIDE_TAB(s)->alpha_min * 57.29577951308232,
             GLIDE_TAB(s)->alpha_max * 57.29577951308232);
    if (s->strict) {
        snprintf(msg, size, "%s (strict = true)", text);
        return 1;
    }
    if (!s->warned) {
        char full[600];
        s->warned = 1;
        snprintf(full, sizeof full, "%s; CL and CD are held at the nearest end of the range from here on (in_range = "
                 "false; set strict = true to stop instead)", text);
        if (log) log(ctx, 0, full);
    }
    return 0;
}

/* --- Dormand-Prince 5(4), as glidecore/runtime/stepping.py ------------------------------------------------------ */
static const double DP_C[6] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0};
static const double DP_A[6][5] = {
    {0, 0, 0, 0, 0},
    {1.0 / 5, 0, 0, 0, 0},
    {3.0 / 40, 9.0 / 40, 0, 0, 0},
    {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656}};
static const double DP_B[6] = {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84};
static const double DP_E[7] = {-71.0 / 57600, 0.0, 71.0 / 16695, -71.0 / 1920, 17253.0 / 339200, -22.0 / 525, 1.0 / 40};
static const double DP_P[7][4] = {
    {1.0, -8048581381.0 / 2820520608, 8663915743.0 / 2820520608, -12715105075.0 / 11282082432},
    {0.0, 0.0, 0.0, 0.0},
    {0.0, 131558114200.0 / 32700410799, -68118460800.0 / 10900136933, 87487479700.0 / 32700410799},
    {0.0, -1754552775.0 / 470086768, 14199869525.0 / 1410260304, -10690763975.0 / 1880347072},
    {0.0, 127303824393.0 / 49829197408, -318862633887.0 / 49829197408, 701980252875.0 / 199316789632},
    {0.0, -282668133.0 / 205662961, 2019193451.0 / 616988883, -1453857185.0 / 822651844},
    {0.0, 40617522.0 / 29380423, -110615467.0 / 29380423, 69997945.0 / 29380423}};
#define DP_SAFETY 0.9
#define DP_MIN_FACTOR 0.2
#define DP_MAX_FACTOR 10.0
#define GLIDE_N 4

/* the event of a step: 0 none, 1 the ground (z), 2 strict: min(ground, data-range margin) or the margin */
typedef struct { int kind, ground; double pitch; const glide_tables *tab; } glide_event;

static double glide_event_value(const glide_event *e, const double *y)
{
    double m;
    if (e->kind == 1) return y[1];
    m = glide_range_margin_t(e->tab, glide_gamma(y[2], y[3]) + e->pitch);
    if (e->ground) return y[1] < m ? y[1] : m;
    return m;
}

static void dp_stages(const glide_state *s, double pitch, double t, const double *y, double h, const double *k1,
                      double K[7][GLIDE_N], double *y_new)
{
    double tmp[GLIDE_N];
    int j;
    (void)t;
    memcpy(K[0], k1, sizeof(double) * GLIDE_N);
    for (j = 0; j < GLIDE_N; j++) tmp[j] = y[j] + h * (DP_A[1][0] * K[0][j]);
    glide_rhs(s, pitch, tmp, K[1]);
    for (j = 0; j < GLIDE_N; j++) tmp[j] = y[j] + h * (DP_A[2][0] * K[0][j] + DP_A[2][1] * K[1][j]);
    glide_rhs(s, pitch, tmp, K[2]);
    for (j = 0; j < GLIDE_N; j++) tmp[j] = y[j] + h * (DP_A[3][0] * K[0][j] + DP_A[3][1] * K[1][j] + DP_A[3][2] * K[2][j]);
    glide_rhs(s, pitch, tmp, K[3]);
    for (j = 0; j < GLIDE_N; j++)
        tmp[j] = y[j] + h * (DP_A[4][0] * K[0][j] + DP_A[4][1] * K[1][j] + DP_A[4][2] * K[2][j] + DP_A[4][3] * K[3][j]);
    glide_rhs(s, pitch, tmp, K[4]);
    for (j = 0; j < GLIDE_N; j++)
        tmp[j] = y[j] + h * (DP_A[5][0] * K[0][j] + DP_A[5][1] * K[1][j] + DP_A[5][2] * K[2][j] + DP_A[5][3] * K[3][j]
                             + DP_A[5][4] * K[4][j]);
    glide_rhs(s, pitch, tmp, K[5]);
    for (j = 0; j < GLIDE_N; j++)
        y_new[j] = y[j] + h * (DP_B[0] * K[0][j] + DP_B[2] * K[2][j] + DP_B[3] * K[3][j] + DP_B[4] * K[4][j]
                               + DP_B[5] * K[5][j]);
    glide_rhs(s, pitch, y_new, K[6]);
}

static double dp_error(const double *y, const double *y_new, double h, double K[7][GLIDE_N])
{
    double err = 0.0;
    int j;
    for (j = 0; j < GLIDE_N; j++) {
        double d = h * (DP_E[0] * K[0][j] + DP_E[2] * K[2][j] + DP_E[3] * K[3][j] + DP_E[4] * K[4][j]
                        + DP_E[5] * K[5][j] + DP_E[6] * K[6][j]);
        double sc = GLIDE_ATOL + (fabs(y[j]) > fabs(y_new[j]) ? fabs(y[j]) : fabs(y_new[j])) * GLIDE_RTOL;
        err += (d / sc) * (d / sc);
    }
    return sqrt(err / GLIDE_N);
}

static void dp_dense(const double *y, double h, double K[7][GLIDE_N], double x, double *out)
{
    double p[4];
    int j, m, q;
    p[0] = x; p[1] = x * x; p[2] = pow(x, 3.0); p[3] = pow(x, 4.0);
    for (j = 0; j < GLIDE_N; j++) {
        double sm = 0.0;
        for (m = 0; m < 7; m++) {
            double sq = 0.0;
            for (q = 0; q < 4; q++) sq += DP_P[m][q] * p[q];
            sm += K[m][j] * sq;
        }
        out[j] = y[j] + h * sm;
    }
}

static double dp_initial_step(const glide_state *s, double pitch, const double *y, const double *f0)
{
    double scale[GLIDE_N], y1[GLIDE_N], f1[GLIDE_N], d0 = 0.0, d1 = 0.0, d2 = 0.0, h0, h1;
    int j;
    for (j = 0; j < GLIDE_N; j++) scale[j] = GLIDE_ATOL + fabs(y[j]) * GLIDE_RTOL;
    for (j = 0; j < GLIDE_N; j++) d0 += (y[j] / scale[j]) * (y[j] / scale[j]);
    d0 = sqrt(d0 / GLIDE_N);
    for (j = 0; j < GLIDE_N; j++) d1 += (f0[j] / scale[j]) * (f0[j] / scale[j]);
    d1 = sqrt(d1 / GLIDE_N);
    h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    for (j = 0; j < GLIDE_N; j++) y1[j] = y[j] + h0 * 1.0 * f0[j];
    glide_rhs(s, pitch, y1, f1);
    for (j = 0; j < GLIDE_N; j++) d2 += ((f1[j] - f0[j]) / scale[j]) * ((f1[j] - f0[j]) / scale[j]);
    d2 = sqrt(d2 / GLIDE_N) / h0;
    if (d1 <= 1e-15 && d2 <= 1e-15) h1 = (1e-6 > h0 * 1e-3) ? 1e-6 : h0 * 1e-3;
    else h1 = pow(0.01 / (d1 > d2 ? d1 : d2), 0.2);
    return (100 * h0 < h1) ? 100 * h0 : h1;
}

/* where the event crosses zero inside [t, t + h]: Illinois on the dense output, then secant iterations on
 * full steps from t (stepping.py's _locate); the state there goes to ye, the time is returned */
static double dp_locate(const glide_state *s, double pitch, const glide_event *ev, double t, const double *y, double h,
                        double K[7][GLIDE_N], double g0, double g1, double *ye)
{
    double a = 0.0, b = 1.0, ga = g0, gb = g1, x, gx, tmp[GLIDE_N], KK[7][GLIDE_N];
    double x0, x1, x2, g_0, g_1, y0_[GLIDE_N], y1_[GLIDE_N], f0[GLIDE_N];
    int side = 0, it;
    for (it = 0; it < 100; it++) {
        if (b - a <= 1e-13) break;
        x = (a * gb - b * ga) / (gb - ga);
        dp_dense(y, h, K, x, tmp);
        gx = glide_event_value(ev, tmp);
        if (gx > 0.0) {
            a = x; ga = gx;
            if (side == -1) gb *= 0.5;
            side = -1;
        } else {
            b = x; gb = gx;
            if (side == 1) ga *= 0.5;
            side = 1;
            if (gx == 0.0) break;
        }
    }
    memcpy(f0, K[0], sizeof f0);
    x0 = b;
    dp_stages(s, pitch, t, y, x0 * h, f0, KK, y0_);
    g_0 = glide_event_value(ev, y0_);
    x1 = x0 > 0 ? x0 * (1.0 - 1e-7) : 1e-7;
    dp_stages(s, pitch, t, y, x1 * h, f0, KK, y1_);
    g_1 = glide_event_value(ev, y1_);
    for (it = 0; it < 20; it++) {
        if (g_1 == g_0) break;
        x2 = x1 - g_1 * (x1 - x0) / (g_1 - g_0);
        x2 = x2 < 0.0 ? 0.0 : (x2 > 1.0 ? 1.0 : x2);
        x0 = x1; g_0 = g_1; memcpy(y0_, y1_, sizeof y0_);
        x1 = x2;
        dp_stages(s, pitch, t, y, x1 * h, f0, KK, y1_);
        g_1 = glide_event_value(ev, y1_);
        if (fabs(x1 - x0) <= 4e-16 * (1.0 > x1 ? 1.0 : x1) || g_1 == 0.0) break;
    }
    memcpy(ye, y1_, sizeof y1_);
    return t + x1 * h;
}

/* integrate from t to t_end; returns 0 (reached t_end), 1 (event at *t_hit), -1 (failure, message in msg).
 * s->h is the next step to try and persists between calls (0: choose one). */
static int dp_advance(glide_state *s, double pitch, double t, double *y, double t_end, const glide_event *ev,
                      double *t_hit, char *msg, size_t size)
{
    double f0[GLIDE_N], K[7][GLIDE_N], y_new[GLIDE_N], g0 = 0.0, g1, h, err, factor = 1.0, remaining, t_new;
    int last, j;
    glide_rhs(s, pitch, y, f0);
    if (s->h <= 0.0) s->h = dp_initial_step(s, pitch, y, f0);
    if (ev->kind) g0 = glide_event_value(ev, y);
    for (;;) {
        remaining = t_end - t;
        if (remaining <= 4e-16 * (1.0 > fabs(t_end) ? 1.0 : fabs(t_end))) return 0;
        h = s->h;
        last = h >= remaining;
        if (last) h = remaining;
        for (;;) {
            if (h < 1e-14 * (1.0 > fabs(t) ? 1.0 : fabs(t))) {
                snprintf(msg, size, "the integrator failed: step size %.3g fell below rounding at t = %.17g", h, t);
                return -1;
            }
            dp_stages(s, pitch, t, y, h, f0, K, y_new);
            err = dp_error(y, y_new, h, K);
            if (err != err) {
                snprintf(msg, size, "the integrator failed: non-finite derivatives at t = %.17g", t);
                return -1;
            }
            if (err < 1.0) {
                if (err == 0.0) factor = DP_MAX_FACTOR;
                else { factor = DP_SAFETY * pow(err, -0.2); if (factor > DP_MAX_FACTOR) factor = DP_MAX_FACTOR; }
                break;
            }
            {
                double shrink = DP_SAFETY * pow(err, -0.2);
                h *= (DP_MIN_FACTOR > shrink ? DP_MIN_FACTOR : shrink);
            }
            last = 0;
        }
        t_new = last ? t_end : t + h;
        if (ev->kind) {
            g1 = glide_event_value(ev, y_new);
            if (g0 > 0.0 && 0.0 >= g1) {
                double ye[GLIDE_N];
                *t_hit = dp_locate(s, pitch, ev, t, y, h, K, g0, g1, ye);
                s->h = h * factor;
                memcpy(y, ye, sizeof ye);
                return 1;
            }
            g0 = g1;
        }
        s->h = h * factor;
        t = t_new;
        for (j = 0; j < GLIDE_N; j++) { y[j] = y_new[j]; f0[j] = K[6][j]; }
        if (last) return 0;
    }
}

/* --- the FMU's operations (glidecore/runtime/core.py) ---------------------------------------------------------------- */
#ifdef GLIDE_RUNTIME_TABLES
/* a state with the defaults of the tables t (which it points at from now on) */
static void glide_defaults(glide_state *s, const glide_tables *t)
{
    memset(s, 0, sizeof *s);
    s->tab = t;
    s->mass = t->def_mass; s->area = t->def_area; s->chord = t->def_chord; s->rho = t->def_rho;
    s->g = t->def_g; s->x0 = t->def_x0; s->z0 = t->def_z0; s->vx0 = t->def_vx0; s->vz0 = t->def_vz0;
    s->rescaled = t->def_rescaled; s->strict = t->def_strict;
    s->x = s->x0; s->z = s->z0; s->vx = s->vx0; s->vz = s->vz0;
}
#endif

static void glide_reset_state(glide_state *s)
{
    s->x = s->x0; s->z = s->z0; s->vx = s->vx0; s->vz = s->vz0;
    s->landed = 0; s->landing_time = 0.0; s->warned = 0; s->h = 0.0;
}

/* enter the glide (end of initialization): 0, or 1 with the reason in msg */
static int glide_start(glide_state *s, glide_log_fn log, void *ctx, char *msg, size_t size)
{
    if (!glide_valid(s)) { glide_problems(s, msg, size); return 1; }
    if (s->vx0 == 0.0 && s->vz0 == 0.0) {
        snprintf(msg, size, "parameters vx0 = vz0 = 0: a glide needs a launch speed > 0 (the angle of attack is "
                 "undefined at rest)");
        return 1;
    }
    glide_reset_state(s);
    return glide_note_range(s, log, ctx, msg, size);
}

/* one co-simulation step from t by h: 0 ok, 2 landed in this step, 3 already landed (stop), 1 failed (state
 * unchanged, reason in msg) */
static int glide_do_step(glide_state *s, double t, double h, glide_log_fn log, void *ctx, char *msg, size_t size)
{
    double y[GLIDE_N], t1 = t + h, h_saved;
    glide_event ev;
    int hit;
    if (s->landed) { s->time = t + h; return 3; }
    if (!(h > 0.0 && h <= GLIDE_MAX_STEP)) {
        snprintf(msg, size, "communication step size %g must be positive and at most %g (the FMU's bound on one step)",
                 h, GLIDE_MAX_STEP);
        return 1;
    }
    if (!glide_valid(s)) { glide_problems(s, msg, size); return 1; }
    if (glide_note_range(s, log, ctx, msg, size)) return 1;
    ev.pitch = s->pitch;
    ev.tab = GLIDE_TAB(s);
    ev.ground = s->z0 > 0.0;
    ev.kind = s->strict ? 2 : (ev.ground ? 1 : 0);
    y[0] = s->x; y[1] = s->z; y[2] = s->vx; y[3] = s->vz;
    h_saved = s->h;
    hit = dp_advance(s, s->pitch, t, y, t + h, &ev, &t1, msg, size);
    if (hit < 0) { s->h = h_saved; return 1; }
    if (hit && s->strict && !(ev.ground && y[1] <= 1e-12 * (1.0 > fabs(s->z0) ? 1.0 : fabs(s->z0)))) {
        s->h = h_saved;
        snprintf(msg, size, "the angle of attack reaches the edge of the data range (%.6g deg) at t = %.9g, inside this "
                 "step (strict = true); the step is rejected", (glide_gamma(y[2], y[3]) + s->pitch) * 57.29577951308232, t1);
        return 1;
    }
    s->x = y[0]; s->z = y[1]; s->vx = y[2]; s->vz = y[3];
    s->time = t + h;
    if (hit) {
        if (fabs(s->z) < 1e-9) s->z = 0.0;
        s->landed = 1;
        s->landing_time = t1;
        return 2;
    }
    if (glide_note_range(s, log, ctx, msg, size)) return 1;
    return 0;
}

/* model exchange: (x', z', vx', vz'); 1 with the reason in msg when the parameters or the input are invalid */
static int glide_derivatives(const glide_state *s, double *f, char *msg, size_t size)
{
    double y[GLIDE_N];
    if (s->landed) { f[0] = f[1] = f[2] = f[3] = 0.0; return 0; }
    if (!glide_valid(s)) { glide_problems(s, msg, size); return 1; }
    y[0] = s->x; y[1] = s->z; y[2] = s->vx; y[3] = s->vz;
    glide_rhs(s, s->pitch, y, f);
    return 0;
}

/* [z (1 without a ground or once landed), alpha - alpha_min, alpha_max - alpha] (1 where unbounded) */
static void glide_event_indicators(const glide_state *s, double *e)
{
    double alpha = glide_gamma(s->vx, s->vz) + s->pitch;
    e[0] = (s->z0 > 0.0 && !s->landed) ? s->z : 1.0;
    e[1] = glide_finite(GLIDE_TAB(s)->alpha_min) ? alpha - GLIDE_TAB(s)->alpha_min : 1.0;
    e[2] = glide_finite(GLIDE_TAB(s)->alpha_max) ? GLIDE_TAB(s)->alpha_max - alpha : 1.0;
}

/* after an event or a completed step of the master: land, note the data range; returns 1 to stop */
static int glide_update_discrete(glide_state *s, glide_log_fn log, void *ctx, char *msg, size_t size, int *failed)
{
    *failed = 0;
    if (s->z0 > 0.0 && !s->landed && s->z <= 0.0) {
        s->landed = 1;
        s->landing_time = s->time;
        return 1;
    }
    if (!s->landed) *failed = glide_note_range(s, log, ctx, msg, size);
    return s->landed;
}

/* every output: v, gamma, alpha, ax, az, lift, drag, cl, cd (NaN where invalid parameters make them undefined) */
typedef struct { double v, gamma, alpha, ax, az, lift, drag, cl, cd; int in_range; } glide_outputs;

static void glide_outputs_of(const glide_state *s, glide_outputs *o)
{
    o->v = hypot(s->vx, s->vz);
    o->gamma = glide_gamma(s->vx, s->vz);
    if (!glide_valid(s)) {
        o->alpha = o->ax = o->az = o->lift = o->drag = o->cl = o->cd = NAN;
        o->in_range = 0;
        return;
    }
    {
        double q, k = glide_k(s);
        o->alpha = o->gamma + s->pitch;
        glide_clcd_t(GLIDE_TAB(s), o->alpha, &o->cl, &o->cd);
        glide_accelerations(s, s->vx, s->vz, s->pitch, &o->ax, &o->az);
        q = k * o->v * o->v;
        if (!s->rescaled) { o->lift = s->mass * q * o->cl; o->drag = s->mass * q * o->cd; }
        else { o->lift = q * o->cl / glide_gravity(s); o->drag = q * o->cd / glide_gravity(s); }
        o->in_range = glide_range_margin_t(GLIDE_TAB(s), o->alpha) >= 0.0;
        if (s->landed) o->ax = o->az = 0.0;
    }
}

#endif
