/*
 * bench_silhouette.c — the seed's silhouette features (centroid, principal
 * axis, contour, distance maxima) of a 640x480 frame: milliseconds per
 * frame (issue 16's target: 2 ms), on a T-posed figure and on a full
 * frame of noise blobs around it (labelling has the most to do there).
 * With VIDEO TRUTH.json pairs (kire render-demo's clips and truth), the
 * feature points against the truth: the silhouette from BlazePose's mask,
 * the head top, hand tips and toe tips within 25 px per 640 px of width
 * where they stick out (bench/bench_truth.sh runs it on its renders). Also the whole
 * estimator's frame: features, skin regions, tracking and the lift onto a body.
 * usage: kire_bench_silhouette [VIDEO TRUTH.json]...
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "kire/silhouette.h"
#include "kire/video.h"

enum { W = 640, H = 480 };

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void rect(unsigned char *m, int x0, int y0, int x1, int y1)
{
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) m[y * W + x] = 1;
}

static void figure(unsigned char *m)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            if ((x - 320) * (x - 320) + (y - 70) * (y - 70) <= 26 * 26) m[y * W + x] = 1; /* head */
    rect(m, 311, 94, 329, 112);  /* neck */
    rect(m, 280, 112, 360, 280); /* torso */
    rect(m, 130, 118, 280, 136); /* arms out */
    rect(m, 360, 118, 510, 136);
    rect(m, 284, 270, 312, 455); /* legs */
    rect(m, 328, 270, 356, 455);
}

static double time_features(const unsigned char *m, int *work, int reps, int *n_extrema)
{
    kire_sil_features f;
    kire_error err;
    double best = 1e30;
    for (int r = 0; r < reps; r++) {
        double t0 = now_s();
        if (kire_silhouette_features(m, W, H, NULL, work, &f, &err)) {
            fprintf(stderr, "%s\n", err.msg);
            exit(1);
        }
        double dt = now_s() - t0;
        if (dt < best) best = dt;
        *n_extrema = f.n_extrema;
        kire_sil_features_free(&f);
    }
    return best * 1000;
}

/* The silhouette estimator's whole frame (kire_sil_estimator_frame) on the figure painted in skin
 * and shirt colours, after the skin model has been learned: best milliseconds of reps. */
static double time_estimator(const unsigned char *m, int reps)
{
    kire_image img = {W, H, 3 * W, malloc((size_t)3 * W * H)};
    float *prob = malloc(sizeof(float) * W * H);
    for (int i = 0; i < W * H; i++) {
        int y = i / W, skin = y < 112 || (m[i] && (i % W < 180 || i % W > 460));
        static const uint8_t sk[3] = {224, 172, 140}, sh[3] = {40, 60, 170}, bg[3] = {150, 150, 150};
        memcpy(img.data + 3 * i, !m[i] ? bg : skin ? sk : sh, 3);
        prob[i] = m[i];
    }
    kire_track_opts o;
    kire_track_opts_default(&o);
    o.estimator = KIRE_ESTIMATOR_SILHOUETTE;
    kire_video_info info = {.width = W, .height = H, .fps = 30};
    kire_sil_estimator *e;
    kire_error err;
    double best = 1e30;
    if (kire_sil_estimator_create(NULL, &o, &info, &e, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        exit(1);
    }
    for (int r = 0; r < reps + 20; r++) {
        kire_pose_result res;
        const kire_silhouette_frame *sf;
        double t0 = now_s();
        if (kire_sil_estimator_frame(e, &img, prob, &res, &sf, &err)) {
            fprintf(stderr, "%s\n", err.msg);
            exit(1);
        }
        if (r >= 20 && now_s() - t0 < best) best = now_s() - t0; /* after the skin's 10 frames */
    }
    kire_sil_estimator_free(e);
    free(img.data);
    free(prob);
    return best * 1000;
}

static void row(const char *clip, const char *method, int frames, const int *out, const int *hit, const double *mean)
{
    printf("| %s | %s | %d", clip, method, frames);
    for (int w = 0; w < 5; w++)
        if (out[w]) printf(" | %.0f %% (%.1f px)", 100.0 * hit[w] / out[w], mean[w]);
        else printf(" | -");
    printf(" |\n");
}

/* The feature points of rendered clips against their truth: the contour's nearest maximum, the
 * tracked points (silhouette from BlazePose's mask, and from the clip's background), BlazePose. */
static int score_clips(int argc, char **argv)
{
    printf("| clip | points | frames | head top | left hand | right hand | left toe | right toe |\n"
           "|---|---|---|---|---|---|---|---|\n");
    for (int i = 1; i + 1 < argc; i += 2) {
        kire_error err;
        kire_video *v;
        if (kire_video_open(argv[i], &v, &err)) {
            fprintf(stderr, "%s\n", err.msg);
            return 1;
        }
        double within = 25.0 * kire_video_get_info(v)->width / 640;
        kire_video_close(v);
        const char *name = strrchr(argv[i], '/');
        name = name ? name + 1 : argv[i];
        kire_sil_truth_score s, bg;
        kire_track_opts o;
        kire_track_opts_default(&o);
        if (kire_silhouette_score_clip(argv[i], argv[i + 1], &o, within, &s, &err)) {
            fprintf(stderr, "%s\n", err.msg);
            return 1;
        }
        o.silhouette = KIRE_SILHOUETTE_BACKGROUND;
        if (kire_silhouette_score_clip(argv[i], argv[i + 1], &o, within, &bg, &err)) {
            fprintf(stderr, "%s\n", err.msg);
            return 1;
        }
        row(name, "nearest contour maximum (mask)", s.frames[0], s.out[0], s.hit[0], s.mean_px[0]);
        row(name, "**silhouette estimator (mask)**", s.frames[1], s.out[1], s.hit[1], s.mean_px[1]);
        row(name, "silhouette estimator (background)", bg.frames[1], bg.out[1], bg.hit[1], bg.mean_px[1]);
        row(name, "BlazePose (index, foot index)", s.frames[2], s.out[2], s.hit[2], s.mean_px[2]);
        fflush(stdout);
    }
    return 0;
}

int main(int argc, char **argv)
{
    kire_quiet_backend_logs();
    if (argc > 2) return score_clips(argc, argv);
    unsigned char *m = calloc(W * H, 1);
    int *work = malloc(2 * (size_t)W * H * sizeof *work), n;
    if (!m || !work) return 1;
    figure(m);
    printf("# Kire silhouette features, %dx%d, best of 300 (one core)\n\n", W, H);
    printf("| frame | person pixels | ms per frame | maxima |\n|---|---|---|---|\n");
    int area = 0;
    for (int i = 0; i < W * H; i++) area += m[i];
    double ms = time_features(m, work, 300, &n);
    printf("| T-posed figure | %d | %.3f | %d |\n", area, ms, n);
    srand(1);
    for (int k = 0; k < 400; k++) { /* noise: small blobs everywhere */
        int x = rand() % (W - 4), y = rand() % (H - 4);
        rect(m, x, y, x + 1 + rand() % 3, y + 1 + rand() % 3);
    }
    ms = time_features(m, work, 300, &n);
    printf("| the figure with 400 noise blobs | - | %.3f | %d |\n", ms, n);
    memset(m, 0, W * H);
    figure(m);
    printf("| the whole estimator a frame: features, skin regions, tracking, lift | %d | %.3f | - |\n", area, time_estimator(m, 300));
    free(work);
    free(m);
    return 0;
}
