/* glide's compiled kernels: hot loops of the library in C, on the model of the native FMUs (glide_core.h, with
 * the species' tables in a generated glide_model.h). Each kernel performs the operations of its Python loop in
 * the same order (the build forbids contracting a * b + c into one fused operation), so both give the same
 * numbers; glidecore/kernels/__init__.py builds, caches and calls them. */
#include "glide_core.h"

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
