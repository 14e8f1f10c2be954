/*
 * smooth.c — whole-clip smoothing of one signal by a banded least-squares
 * solve: minimise  sum_i w_i (x_i - y_i)^2 + sum_i lambda_i (x_{i-1} - 2 x_i + x_{i+1})^2.
 * The normal equations are pentadiagonal (symmetric positive definite when
 * at least two samples carry weight); an LDL^T factorisation of bandwidth
 * two solves them in O(n). A per-sample lambda lets fast moves keep their
 * speed while holds are smoothed hard; iteratively reweighted data weights
 * (Huber) keep a wrong sample from dragging its neighbours.
 */
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "smooth.h"

#include <math.h>
#include <string.h>

void kire_smooth_break_at_cuts(const uint8_t *cut, int n, double *lambda)
{
    for (int i = 1; i < n; i++)
        if (cut[i]) lambda[i - 1] = lambda[i] = 0;
}

double kire_smooth_lambda(double cutoff_hz, double fps)
{
    double w = 2 * M_PI * cutoff_hz / fps; /* rad per sample */
    if (w > 2) w = 2;
    return 1.0 / (w * w * w * w);
}

void kire_smooth_solve(const double *y, const double *w, const double *lambda, int n, double *x, double *work)
{
    if (n <= 0) return;
    if (n < 3) {
        double sw = 0, sy = 0;
        for (int i = 0; i < n; i++) sw += w[i], sy += w[i] * y[i];
        for (int i = 0; i < n; i++) x[i] = sw > 0 ? sy / sw : y[i];
        return;
    }
    /* Band of the normal matrix: a0 (diagonal), a1 (first off-diagonal), a2 (second). */
    double *a0 = work, *a1 = work + n, *a2 = work + 2 * n, *b = work + 3 * n;
    for (int i = 0; i < n; i++) {
        a0[i] = w[i] + 1e-9;
        a1[i] = a2[i] = 0;
        b[i] = w[i] * y[i];
    }
    /* Row r of D (r = 1..n-2) is (1, -2, 1) at r-1, r, r+1. */
    for (int r = 1; r < n - 1; r++) {
        double l = lambda[r];
        a0[r - 1] += l, a0[r] += 4 * l, a0[r + 1] += l;
        a1[r - 1] += -2 * l, a1[r] += -2 * l;
        a2[r - 1] += l;
    }
    /* LDL^T in place: d in a0, L's sub-diagonals in a1, a2. */
    for (int i = 0; i < n; i++) {
        double d = a0[i];
        if (i >= 1) d -= a1[i - 1] * a1[i - 1] * a0[i - 1];
        if (i >= 2) d -= a2[i - 2] * a2[i - 2] * a0[i - 2];
        a0[i] = d;
        if (i + 1 < n) {
            double v = a1[i];
            if (i >= 1) v -= a2[i - 1] * a1[i - 1] * a0[i - 1];
            a1[i] = v / d;
        }
        if (i + 2 < n) a2[i] = a2[i] / d;
    }
    for (int i = 0; i < n; i++) { /* L z = b */
        double v = b[i];
        if (i >= 1) v -= a1[i - 1] * x[i - 1];
        if (i >= 2) v -= a2[i - 2] * x[i - 2];
        x[i] = v;
    }
    for (int i = 0; i < n; i++) x[i] /= a0[i];
    for (int i = n - 1; i >= 0; i--) { /* L^T x = z */
        double v = x[i];
        if (i + 1 < n) v -= a1[i] * x[i + 1];
        if (i + 2 < n) v -= a2[i] * x[i + 2];
        x[i] = v;
    }
}

void kire_smooth_robust(const double *const y[], int dims, const double *w, const double *lambda, int n, double delta,
                        double accel_knee, int iters, double *const x[], double *work)
{
    double *wr = work + 4 * (size_t)n, *lr = work + 5 * (size_t)n;
    memcpy(wr, w, (size_t)n * sizeof *wr);
    memcpy(lr, lambda, (size_t)n * sizeof *lr);
    for (int it = 0; it <= iters; it++) {
        for (int d = 0; d < dims; d++) kire_smooth_solve(y[d], wr, lr, n, x[d], work);
        if (it == iters) break;
        /* Huber weights on the joint residual of all dims, and on the second differences. */
        for (int i = 0; i < n; i++) {
            double e2 = 0, a2 = 0;
            for (int d = 0; d < dims; d++) {
                e2 += (x[d][i] - y[d][i]) * (x[d][i] - y[d][i]);
                if (i > 0 && i + 1 < n) {
                    double a = x[d][i - 1] - 2 * x[d][i] + x[d][i + 1];
                    a2 += a * a;
                }
            }
            double e = sqrt(e2), a = sqrt(a2);
            wr[i] = w[i] * (delta > 0 && e > delta ? delta / e : 1.0);
            lr[i] = lambda[i] * (accel_knee > 0 && a > accel_knee ? accel_knee / a : 1.0);
        }
    }
}
