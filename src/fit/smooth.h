/* smooth.h — the banded whole-clip smoother (smooth.c). */
#ifndef KIRE_FIT_SMOOTH_H
#define KIRE_FIT_SMOOTH_H

#include <stdint.h>

/* Lambda of the second-difference penalty whose half-power cutoff is
 * cutoff_hz at fps samples per second. */
double kire_smooth_lambda(double cutoff_hz, double fps);

/* No second difference straddles a cut (cut[i]: sample i starts a new
 * shot): lambda zeroed either side of each, so one shot's motion is not
 * smeared into the next. */
void kire_smooth_break_at_cuts(const uint8_t *cut, int n, double *lambda);

/* Solves (W + D^T Lambda D) x = W y for one signal of n samples; lambda[i]
 * weighs the second difference centred on sample i (lambda[0] and
 * lambda[n-1] unused). work holds 4n doubles. */
void kire_smooth_solve(const double *y, const double *w, const double *lambda, int n, double *x, double *work);

/* The same for dims signals sharing weights, with `iters` Huber
 * reweightings: of the joint residual (delta, in the signals' units; 0 =
 * none) so a wrong sample does not drag its neighbours, and of the second
 * differences (accel_knee, signal units per sample^2; 0 = none) so a sharp
 * acceleration (a punch's start and stop) is penalised linearly, not
 * quadratically, and survives while small tremble is removed.
 * work holds 6n doubles. */
void kire_smooth_robust(const double *const y[], int dims, const double *w, const double *lambda, int n, double delta,
                        double accel_knee, int iters, double *const x[], double *work);

#endif
