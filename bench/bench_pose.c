/*
 * bench_pose.c — speed of Kire's BlazePose runtime (a benchmark, not a
 * test): ms per inference of each model on each backend, GFLOP/s achieved
 * against this machine's measured FP32 peak, and frames per second of
 * decode alone and decode + pose on a 1280x720 clip.
 *
 * usage: kire_bench [--clip PATH] [--runs N]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "kire/clock.h"
#include "kire/landmarks.h"
#include "kire/nn.h"
#include "kire/video.h"

#ifndef KIRE_SHARED_DATA
#define KIRE_SHARED_DATA "../shared/data"
#endif


static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Peak FP32 throughput of one core: 12 independent FMA chains of 8 or 16 lanes. */
typedef float v8 __attribute__((vector_size(32)));
typedef float v16 __attribute__((vector_size(64)));

__attribute__((target("avx2,fma"))) static double peak_avx2(long iters)
{
    v8 acc[12];
    for (int i = 0; i < 12; i++) acc[i] = (v8){0} + (float)i * 1e-3f;
    v8 m = (v8){0} + 0.999999f, a = (v8){0} + 1e-7f;
    double t0 = kire_clock_seconds();
    for (long k = 0; k < iters; k++)
        for (int i = 0; i < 12; i++) acc[i] = acc[i] * m + a;
    double t = kire_clock_seconds() - t0;
    float s = 0;
    for (int i = 0; i < 12; i++) s += acc[i][0];
    if (s == 12345.0f) puts("");
    return 12.0 * 8 * 2 * iters / t / 1e9;
}

__attribute__((target("avx512f"))) static double peak_avx512(long iters)
{
    v16 acc[12];
    for (int i = 0; i < 12; i++) acc[i] = (v16){0} + (float)i * 1e-3f;
    v16 m = (v16){0} + 0.999999f, a = (v16){0} + 1e-7f;
    double t0 = kire_clock_seconds();
    for (long k = 0; k < iters; k++)
        for (int i = 0; i < 12; i++) acc[i] = acc[i] * m + a;
    double t = kire_clock_seconds() - t0;
    float s = 0;
    for (int i = 0; i < 12; i++) s += acc[i][0];
    if (s == 12345.0f) puts("");
    return 12.0 * 16 * 2 * iters / t / 1e9;
}

static double time_model(const kire_nn_model *m, kire_nn_backend be, int threads, int runs)
{
    kire_nn_session *s;
    kire_error err;
    kire_nn_opts o = {be, threads};
    if (kire_nn_session_create(m, &o, &s, &err)) return -1;
    const kire_nn_tensor *in = &m->tensors[m->inputs[0]];
    float *x = kire_nn_input(s, 0);
    for (size_t i = 0; i < in->count; i++) x[i] = (float)((i * 7919) % 255) / 255.0f;
    kire_nn_run(s, &err); /* warm-up */
    double *t = malloc((size_t)runs * sizeof *t);
    for (int r = 0; r < runs; r++) {
        double t0 = kire_clock_seconds();
        kire_nn_run(s, &err);
        t[r] = (kire_clock_seconds() - t0) * 1e3;
    }
    qsort(t, (size_t)runs, sizeof *t, cmpd);
    double med = t[runs / 2];
    free(t);
    kire_nn_session_free(s);
    return med;
}

int main(int argc, char **argv)
{
    const char *clip = NULL;
    int runs = 30;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--clip") && i + 1 < argc) clip = argv[++i];
        else if (!strcmp(argv[i], "--runs") && i + 1 < argc) runs = atoi(argv[++i]);
    }
    if (runs < 3) runs = 3;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int has512 = __builtin_cpu_supports("avx512f"), has2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    double core_peak = has512 ? peak_avx512(20000000) : has2 ? peak_avx2(20000000) : 0;
    double peak = core_peak * (double)cores;
    printf("# Kire pose benchmark\n\n");
    printf("machine: %ld cores, FP32 peak %.1f GFLOP/s per core (%s FMA, measured), %.1f GFLOP/s total\n\n", cores,
           core_peak, has512 ? "AVX-512" : "AVX2", peak);
    static const char *files[4] = {"pose_detection.tflite", "pose_landmark_lite.tflite", "pose_landmark_full.tflite",
                                   "pose_landmark_heavy.tflite"};
    printf("| model | GFLOP | reference ms | XNNPACK 1 thread ms | XNNPACK %ld threads ms | GFLOP/s | %% of peak |\n", cores);
    printf("|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < 4; i++) {
        char path[1200];
        snprintf(path, sizeof path, "%s/%s", kire_default_model_dir(), files[i]);
        kire_nn_model *m;
        kire_error err;
        if (kire_nn_model_load(path, &m, &err)) {
            fprintf(stderr, "kire_bench: %s\n", err.msg);
            return 1;
        }
        double ref = time_model(m, KIRE_NN_REFERENCE, 1, 3);
        double x1 = time_model(m, KIRE_NN_XNNPACK, 1, runs);
        double xn = time_model(m, KIRE_NN_XNNPACK, (int)cores, runs);
        double gflops = m->flops / (xn * 1e-3) / 1e9;
        printf("| %s | %.3f | %.1f | %.2f | %.2f | %.1f | %.0f%% |\n", files[i], m->flops / 1e9, ref, x1, xn, gflops,
               peak > 0 ? 100 * gflops / peak : 0);
        kire_nn_model_free(m);
    }
    char def[2048];
    if (!clip) {
        snprintf(def, sizeof def, "%s/videos/openpose_video.avi", KIRE_SHARED_DATA);
        clip = def;
    }
    kire_video *v;
    kire_error err;
    if (kire_video_open(clip, &v, &err)) {
        printf("\n(no clip for the decode + pose figures: %s)\n", err.msg);
        return 0;
    }
    const kire_video_info *info = kire_video_get_info(v);
    printf("\nclip: %s (%dx%d %s, %.0f fps)\n\n", clip, info->width, info->height, info->codec, info->fps);
    double t0 = kire_clock_seconds();
    int frames = 0;
    for (;;) {
        const kire_image *f;
        double t;
        int got;
        if (kire_video_next(v, &f, &t, &got, &err) || !got) break;
        frames++;
    }
    double dec = kire_clock_seconds() - t0;
    kire_video_close(v);
    printf("| stage | frames | fps | ms/frame |\n|---|---|---|---|\n");
    printf("| decode + RGB conversion | %d | %.1f | %.2f |\n", frames, frames / dec, dec * 1e3 / frames);
    static const kire_pose_model_kind kinds[3] = {KIRE_POSE_LITE, KIRE_POSE_FULL, KIRE_POSE_HEAVY};
    for (int k = 0; k < 3; k++) {
        kire_track_opts o;
        kire_track_opts_default(&o);
        o.pose.model = kinds[k];
        kire_track_summary s;
        if (kire_track_video(clip, &o, NULL, &s, &err)) {
            fprintf(stderr, "kire_bench: %s\n", err.msg);
            return 1;
        }
        printf("| decode + pose (%s) | %lld | %.1f | %.2f (model %.2f) |\n", kire_pose_model_name(kinds[k]),
               (long long)s.frames, s.frames / s.seconds, s.seconds * 1e3 / s.frames, s.infer_ms / s.frames);
    }
    return 0;
}
