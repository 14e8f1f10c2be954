/*
 * path.h — the C1 path of a trajectory between its frames (uniform
 * Catmull-Rom), inline for the tight loops of segmentation, emphasis and
 * metrics; kire_trajectory_at (kire/blocks.h) is the same function.
 */
#ifndef KIRE_BLOCKS_PATH_H
#define KIRE_BLOCKS_PATH_H

#include <math.h>

static inline void kire_path_at(const float *x, int F, double t, double out[3])
{
    if (F < 1) {
        out[0] = out[1] = out[2] = 0;
        return;
    }
    if (t < 0) t = 0;
    if (t > F - 1) t = F - 1;
    int f1 = (int)floor(t);
    if (f1 > F - 2) f1 = F - 2 > 0 ? F - 2 : 0;
    int f2 = f1 + 1 < F ? f1 + 1 : f1, f0 = f1 > 0 ? f1 - 1 : f1, f3 = f2 + 1 < F ? f2 + 1 : f2;
    double s = t - f1, s2 = s * s, s3 = s2 * s;
    /* Cubic Hermite with tangents (p[i+1] - p[i-1]) / 2, one-sided at the ends. */
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    for (int c = 0; c < 3; c++) {
        double p0 = x[(size_t)f0 * 3 + c], p1 = x[(size_t)f1 * 3 + c], p2 = x[(size_t)f2 * 3 + c], p3 = x[(size_t)f3 * 3 + c];
        double m1 = (p2 - p0) / (f2 - f0 > 0 ? f2 - f0 : 1), m2 = (p3 - p1) / (f3 - f1 > 0 ? f3 - f1 : 1);
        out[c] = h00 * p1 + h10 * m1 + h01 * p2 + h11 * m2;
    }
}

#endif
