/*
 * smoothing.c — MediaPipe's one-euro filter and low-pass filter, with the
 * same float state and the same rate estimate from timestamps (seconds).
 */
#include "pose_internal.h"

#include <math.h>

float pose_lowpass_apply(pose_lowpass *f, float alpha, float value)
{
    float result = f->initialized ? alpha * value + (1.0f - alpha) * f->stored : value;
    f->initialized = 1;
    f->raw = value;
    f->stored = result;
    return result;
}

void pose_one_euro_init(pose_one_euro *f, double min_cutoff, double beta, double derivate_cutoff)
{
    f->frequency = 30.0;
    f->min_cutoff = min_cutoff;
    f->beta = beta;
    f->derivate_cutoff = derivate_cutoff;
    f->last_time = -1.0;
    f->x.initialized = f->dx.initialized = 0;
}

static double alpha_for(double frequency, double cutoff)
{
    double te = 1.0 / frequency, tau = 1.0 / (2.0 * M_PI * cutoff);
    return 1.0 / (1.0 + tau / te);
}

double pose_one_euro_apply(pose_one_euro *f, double t, double value_scale, double value)
{
    if (f->last_time >= 0 && t <= f->last_time) return value;
    if (f->last_time >= 0) f->frequency = 1.0 / (t - f->last_time);
    f->last_time = t;
    double dvalue = f->x.initialized ? (value - f->x.raw) * value_scale * f->frequency : 0.0;
    double edvalue = pose_lowpass_apply(&f->dx, (float)alpha_for(f->frequency, f->derivate_cutoff), (float)dvalue);
    double cutoff = f->min_cutoff + f->beta * fabs(edvalue);
    return pose_lowpass_apply(&f->x, (float)alpha_for(f->frequency, cutoff), (float)value);
}
