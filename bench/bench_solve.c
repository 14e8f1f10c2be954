/*
 * bench_solve.c — time of the fit on long clips: landmarks made from Kire's
 * demo motion (exact, plus noise of 1.5 cm and 3 px) for 1, 2, 5 and 10
 * minutes at 30 fps, fitted by the whole-clip solve and by the per-frame
 * fit. The target: 10 minutes (18,000 frames) in 10 s or less on
 * two cores. A benchmark: prints figures, never fails on them.
 *
 * usage: kire_bench_solve
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kire/clock.h"
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/render.h"

/* BlazePose's 33 points from Kire's joints (world axes), roughly where the model puts them. */
static void points(const float *wp, const float *ep, int k, double P[KIRE_POSE_N][3])
{
    const int J = KIRE_J_COUNT;
#define JP(j) (&wp[((size_t)k * J + (j)) * 3])
#define EP(j) (&ep[((size_t)k * J + (j)) * 3])
    static const int direct[][2] = {{23, KIRE_J_LUPLEG}, {24, KIRE_J_RUPLEG}, {11, KIRE_J_LARM}, {12, KIRE_J_RARM},
                                    {13, KIRE_J_LFOREARM}, {14, KIRE_J_RFOREARM}, {15, KIRE_J_LHAND}, {16, KIRE_J_RHAND},
                                    {25, KIRE_J_LLEG}, {26, KIRE_J_RLEG}, {27, KIRE_J_LFOOT}, {28, KIRE_J_RFOOT}};
    for (int i = 0; i < KIRE_POSE_N; i++)
        for (int c = 0; c < 3; c++) P[i][c] = JP(KIRE_J_HEAD)[c] + (c == 1 ? 0.08 : 0);
    for (size_t i = 0; i < sizeof direct / sizeof direct[0]; i++)
        for (int c = 0; c < 3; c++) P[direct[i][0]][c] = JP(direct[i][1])[c];
    for (int c = 0; c < 3; c++) {
        P[31][c] = EP(KIRE_J_LTOE)[c], P[32][c] = EP(KIRE_J_RTOE)[c];
        P[29][c] = JP(KIRE_J_LFOOT)[c] + (c == 1 ? -0.06 : c == 2 ? -0.04 : 0);
        P[30][c] = JP(KIRE_J_RFOOT)[c] + (c == 1 ? -0.06 : c == 2 ? -0.04 : 0);
        for (int s = 0; s < 2; s++) {
            const float *e = EP(s ? KIRE_J_RHAND : KIRE_J_LHAND);
            P[17 + s][c] = e[c] - (c == 2 ? 0.02 : 0), P[19 + s][c] = e[c] + (c == 2 ? 0.02 : 0), P[21 + s][c] = e[c];
        }
    }
    P[7][0] += 0.07, P[8][0] -= 0.07, P[0][2] += 0.1;
#undef JP
#undef EP
}

static int make_landmarks(double seconds, kire_landmarks *lm)
{
    kire_motion m;
    kire_error err;
    if (kire_demo_motion(seconds, 30, &m, &err)) return 0;
    const int J = m.skel.n_joints, F = m.n_frames;
    float *wp = malloc((size_t)F * J * 3 * sizeof(float)), *wr = malloc((size_t)F * J * 4 * sizeof(float)),
          *ep = malloc((size_t)F * J * 3 * sizeof(float));
    memset(lm, 0, sizeof *lm);
    lm->width = 1280, lm->height = 720, lm->fps = 30;
    int ok = wp && wr && ep;
    if (ok) {
        kire_motion_fk(&m, wp, wr);
        kire_motion_fk_ends(&m, wp, wr, ep);
    }
    const double f = 640 / tan(M_PI / 6), cam[3] = {0, 1.0, 3.5};
    unsigned seed = 1;
    for (int k = 0; ok && k < F; k++) {
        double P[KIRE_POSE_N][3];
        points(wp, ep, k, P);
        kire_pose_result r;
        memset(&r, 0, sizeof r);
        r.present = 1;
        double h[3] = {0.5 * (P[23][0] + P[24][0]), 0.5 * (P[23][1] + P[24][1]), 0.5 * (P[23][2] + P[24][2])};
        for (int i = 0; i < KIRE_POSE_N; i++) {
            double nz[3];
            for (int c = 0; c < 3; c++) nz[c] = 0.015 * (2.0 * rand_r(&seed) / RAND_MAX - 1);
            r.world[i][0] = (float)(P[i][0] - h[0] + nz[0]);
            r.world[i][1] = (float)(-(P[i][1] - h[1]) + nz[1]);
            r.world[i][2] = (float)(-(P[i][2] - h[2]) + nz[2]);
            double x = P[i][0] - cam[0], y = -(P[i][1] - cam[1]), z = cam[2] - P[i][2];
            r.image[i][0] = (float)(f * x / z + 640 + 3 * (2.0 * rand_r(&seed) / RAND_MAX - 1));
            r.image[i][1] = (float)(f * y / z + 360 + 3 * (2.0 * rand_r(&seed) / RAND_MAX - 1));
            r.image[i][3] = r.image[i][4] = 0.95f;
        }
        ok = kire_landmarks_append(lm, k / 30.0, &r, &err) == KIRE_OK;
    }
    free(wp), free(wr), free(ep);
    kire_motion_free(&m);
    return ok;
}

int main(void)
{
    printf("# Kire fit benchmark: landmarks -> skeleton motion, 30 fps, 2 cores\n\n");
    printf("| clip | frames | whole-clip solve s | per-frame fit s | whole-clip us/frame |\n|---|---|---|---|---|\n");
    static const double minutes[] = {1, 2, 5, 10};
    for (int i = 0; i < 4; i++) {
        kire_landmarks lm;
        if (!make_landmarks(60 * minutes[i], &lm)) {
            fprintf(stderr, "kire_bench_solve: could not make the landmarks\n");
            return 1;
        }
        double t[2];
        for (int s = 0; s < 2; s++) {
            kire_fit_opts o;
            kire_fit_opts_default(&o);
            o.solver = s ? KIRE_FIT_PER_FRAME : KIRE_FIT_CLIP;
            kire_motion m;
            kire_error err;
            double t0 = kire_clock_seconds();
            if (kire_fit_motion(&lm, &o, &m, NULL, &err)) {
                fprintf(stderr, "kire_bench_solve: %s\n", err.msg);
                return 1;
            }
            t[s] = kire_clock_seconds() - t0;
            kire_motion_free(&m);
        }
        printf("| %.0f min | %d | %.2f | %.2f | %.0f |\n", minutes[i], lm.n_frames, t[0], t[1], 1e6 * t[0] / lm.n_frames);
        fflush(stdout);
        kire_landmarks_free(&lm);
    }
    return 0;
}
