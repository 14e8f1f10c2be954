/*
 * bench_emphasis.c — time to segment and emphasise a BVH (default: the 63 s
 * Bandai Namco dance), and how it grows with clip length (the clip repeated
 * 1, 2, 4 and 8 times). A benchmark: prints figures, never fails on them.
 *
 * usage: kire_bench_emphasis [FILE.bvh]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kire/clock.h"
#include "kire/bvh.h"
#include "kire/emphasis.h"

#ifndef KIRE_SHARED_DATA
#define KIRE_SHARED_DATA "../shared/data"
#endif


static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    char def[1024];
    snprintf(def, sizeof def, "%s/bvh/bandai-namco/dataset-1_dance-short_normal_001.bvh", KIRE_SHARED_DATA);
    const char *path = argc > 1 ? argv[1] : def;
    kire_motion in;
    kire_error err;
    if (kire_bvh_read(path, NULL, &in, &err)) {
        fprintf(stderr, "kire_bench_emphasis: %s\n", err.msg);
        return 1;
    }
    printf("# Kire emphasis benchmark\n\n%s: %d frames, %.1f s at %.0f fps, %d joints\n\n", path, in.n_frames,
           in.n_frames * in.frame_time, 1 / in.frame_time, in.skel.n_joints);
    printf("| repeats | frames | seconds of motion | segment + emphasise ms (median of 7) | us per frame | of which penetration check + resolve ms |\n|---|---|---|---|---|---|\n");
    const int J = in.skel.n_joints;
    for (int rep = 1; rep <= 8; rep *= 2) {
        kire_motion m;
        if (kire_motion_alloc(&m, &in.skel, in.n_frames * rep, in.frame_time, &err)) return 1;
        for (int r = 0; r < rep; r++) {
            memcpy(&m.local_pos[(size_t)r * in.n_frames * J * 3], in.local_pos, (size_t)in.n_frames * J * 3 * sizeof(float));
            memcpy(&m.local_rot[(size_t)r * in.n_frames * J * 4], in.local_rot, (size_t)in.n_frames * J * 4 * sizeof(float));
        }
        kire_emphasis_opts o;
        kire_emphasis_opts_default(&o);
        double t[7], tp[7];
        for (int k = 0; k < 7; k++) {
            kire_motion out;
            double t0 = kire_clock_seconds();
            if (kire_emphasize(&m, &o, &out, NULL, &err)) {
                fprintf(stderr, "kire_bench_emphasis: %s\n", err.msg);
                return 1;
            }
            t[k] = (kire_clock_seconds() - t0) * 1e3;
            kire_motion_free(&out);
            /* The penetration pass alone, on the emphasised motion without it. */
            kire_emphasis_opts np = o;
            np.penetration = 0;
            if (kire_emphasize(&m, &np, &out, NULL, &err)) return 1;
            kire_collision_body body;
            t0 = kire_clock_seconds();
            if (kire_collision_body_make(&out, &m, &o.body, &body, &err) ||
                kire_penetration_resolve(&out, &body, &o.pen, NULL, &err)) {
                fprintf(stderr, "kire_bench_emphasis: %s\n", err.msg);
                return 1;
            }
            tp[k] = (kire_clock_seconds() - t0) * 1e3;
            kire_motion_free(&out);
        }
        qsort(t, 7, sizeof t[0], cmpd);
        qsort(tp, 7, sizeof tp[0], cmpd);
        printf("| %d | %d | %.0f | %.2f | %.2f | %.2f |\n", rep, m.n_frames, m.n_frames * m.frame_time, t[3], t[3] * 1e3 / m.n_frames,
               tp[3]);
        kire_motion_free(&m);
    }
    kire_motion_free(&in);
    return 0;
}
