/*
 * demo_motion.c — Kire's built-in demo motion on its own skeleton: a 1.7 m
 * person facing the camera, bouncing and swaying, with a fast punch, a wave
 * overhead and a side step. Defined by smooth functions of time, so any
 * length and frame rate can be made; the choreography repeats every 4 s.
 */
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/render.h"

#include <math.h>
#include <string.h>

static double ease(double t, double t0, double t1)
{
    if (t <= t0) return 0;
    if (t >= t1) return 1;
    double u = (t - t0) / (t1 - t0);
    return u * u * (3 - 2 * u);
}

static double mix(double a, double b, double w) { return a + (b - a) * w; }

/* Local rotation of joint j at frame k: Ry(yaw) * Rx(pitch) * Rz(roll), degrees. */
static void set_rot(kire_motion *m, int k, int j, double pitch, double yaw, double roll)
{
    static const int axes[3] = {1, 0, 2};
    double a[3] = {yaw * M_PI / 180, pitch * M_PI / 180, roll * M_PI / 180};
    kire_quat_from_euler(axes, a, 3, &m->local_rot[((size_t)k * m->skel.n_joints + j) * 4]);
}

kire_status kire_demo_motion(double seconds, double fps, kire_motion *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(seconds > 0 && seconds <= 600) || !(fps >= 1 && fps <= 240))
        return kire_error_set(err, KIRE_ERR_ARG, "demo motion: %g s at %g fps is out of range", seconds, fps);
    kire_body b;
    kire_body_default(&b);
    kire_skeleton sk;
    kire_status st = kire_skeleton_make(&b, &sk, err);
    if (st) return st;
    int n = (int)lround(seconds * fps);
    st = kire_motion_alloc(out, &sk, n, 1.0 / fps, err);
    kire_skeleton_free(&sk);
    if (st) return st;
    const int J = KIRE_J_COUNT;
    const double hip_h = b.thigh + b.shin + b.ankle_height;
    for (int k = 0; k < n; k++) {
        double T = k / fps, t = fmod(T, 4.0);
        double bounce = 0.5 - 0.5 * cos(2 * M_PI * 1.25 * T), sway = sin(2 * M_PI * 0.5 * T);
        /* A side step to the right between 2.9 and 3.3 s, back by 3.9 s. */
        double step = ease(t, 2.9, 3.3) - ease(t, 3.6, 3.95);
        float *root = &out->local_pos[(size_t)k * J * 3];
        root[0] = (float)(0.08 * sway + 0.25 * step);
        root[1] = (float)(hip_h - 0.06 * bounce);
        root[2] = (float)(0.04 * sin(2 * M_PI * 0.25 * T));
        set_rot(out, k, KIRE_J_HIPS, 0, 14 * sway, 2 * sway);
        set_rot(out, k, KIRE_J_SPINE, 3, -7 * sway, -1 * sway);
        set_rot(out, k, KIRE_J_CHEST, 4, -5 * sway, 0);
        set_rot(out, k, KIRE_J_NECK, -2, 0, 0);
        set_rot(out, k, KIRE_J_HEAD, -3, 8 * sin(2 * M_PI * 0.35 * T), 0);
        /* Legs: knees bend with the bounce, the thigh and ankle keep the feet flat. */
        double lift = 0.5 - 0.5 * cos(2 * M_PI * ease(t, 2.9, 3.3)); /* right foot lifts during the step */
        for (int side = 0; side < 2; side++) {
            int up = side ? KIRE_J_RUPLEG : KIRE_J_LUPLEG;
            double knee = 28 * bounce + (side ? 35 * lift : 0);
            double hip = -0.5 * knee;
            set_rot(out, k, up, hip, side ? 5 : -5, (side ? 1 : -1) * 2 * sway);
            set_rot(out, k, up + 1, knee, 0, 0);
            set_rot(out, k, up + 2, -0.5 * knee, 0, 0);
            set_rot(out, k, up + 3, 0, 0, 0);
        }
        /* Left arm: relaxed, then a fast punch forward at 1.2 s, held, pulled back. */
        double punch = ease(t, 1.2, 1.32) - ease(t, 1.9, 2.25);
        double le = mix(-62 + 10 * sway, -4, punch), ly = mix(-18, -84, punch), lel = mix(-38, -4, punch);
        set_rot(out, k, KIRE_J_LSHOULDER, 0, 0, mix(0, 4, punch));
        set_rot(out, k, KIRE_J_LARM, 0, ly, le);
        set_rot(out, k, KIRE_J_LFOREARM, 0, lel, 0);
        set_rot(out, k, KIRE_J_LHAND, 0, 0, 0);
        /* Right arm: relaxed, then raised overhead waving from 2.2 s to 3.6 s. */
        double wave = ease(t, 2.15, 2.45) - ease(t, 3.45, 3.8);
        double re = mix(62 - 10 * sway, -55, wave), ry = mix(18, 25, wave);
        double wag = 15 + 30 * (0.5 + 0.5 * sin(2 * M_PI * 2.5 * t));
        set_rot(out, k, KIRE_J_RSHOULDER, 0, 0, mix(0, -8, wave));
        set_rot(out, k, KIRE_J_RARM, 0, ry, re);
        set_rot(out, k, KIRE_J_RFOREARM, 0, mix(38, 0, wave), -wave * wag);
        set_rot(out, k, KIRE_J_RHAND, 0, 0, 0);
    }
    return KIRE_OK;
}
