/*
 * bench_snap.c — the kire a viewer sees, per movement, on every shared BVH
 * (or the files given), at the file's own rate and resampled to 24, 30 and
 * 120 fps, at the default strength. Per file and rate: movements (segments
 * between the input's hand-speed minima, independent of Kire's blocks) and
 * their median normalised time to peak speed before -> after; the hands'
 * path relative to the shoulder against the input's C1 path (95th
 * percentile and max, mm) and the airborne feet's; blocks the ceiling
 * eased and blocks above it; the fastest hand before and after; how well
 * the hands' block boundaries agree with the 30 fps clip's (fraction within
 * 2 frames of 30 fps, both ways); time. The emphasis alone, without the
 * penetration pass (kire_bench_emphasis times that). A benchmark: prints,
 * never fails.
 *
 * usage: kire_bench_snap [FILE.bvh ...]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kire/bvh.h"
#include "kire/clock.h"
#include "kire/emphasis.h"

#ifndef KIRE_SHARED_DATA
#define KIRE_SHARED_DATA "../shared/data"
#endif

static const char *const shared[] = {
    "bvh/bandai-namco/dataset-1_bow_normal_001.bvh",  "bvh/bandai-namco/dataset-1_dance-short_normal_001.bvh",
    "bvh/bandai-namco/dataset-1_kick_normal_001.bvh", "bvh/bandai-namco/dataset-1_punch_normal_001.bvh",
    "bvh/bandai-namco/dataset-1_run_normal_001.bvh",  "bvh/bandai-namco/dataset-1_walk_normal_001.bvh",
    "bvh/bandai-namco/dataset-2_walk_normal_001.bvh", "bvh/cmu/131_01.bvh",
    "bvh/cmu/131_03.bvh",                             "bvh/cmu/salsa_60_01.bvh",
};

/* Boundary times (s) of both hands' blocks, hand in the high bit. */
typedef struct bounds {
    int n;
    double t[8192];
    int hand[8192];
} bounds;

static void collect(const kire_emphasis_report *r, double dt, bounds *b)
{
    b->n = 0;
    for (int l = 0; l < 2; l++)
        for (int i = 0; i < r->limb[l].blocks.n_cp && b->n < 8192; i++)
            if (r->limb[l].blocks.cp_boundary[i]) {
                b->t[b->n] = r->limb[l].blocks.cp_frame[i] * dt;
                b->hand[b->n++] = l;
            }
}

/* Fraction of a's boundaries with one of b's (same hand) within tol seconds. */
static double matched(const bounds *a, const bounds *b, double tol)
{
    int ok = 0;
    for (int i = 0; i < a->n; i++) {
        int hit = 0;
        for (int j = 0; j < b->n && !hit; j++) hit = b->hand[j] == a->hand[i] && fabs(b->t[j] - a->t[i]) <= tol;
        ok += hit;
    }
    return a->n ? (double)ok / a->n : 1;
}

static int run(const char *path, const kire_motion *m, double fps, const bounds *ref, bounds *got)
{
    kire_emphasis_opts o;
    kire_emphasis_opts_default(&o);
    o.penetration = 0; /* the emphasis alone: the penetration pass moves hands off the path on purpose */
    kire_emphasis_report rep;
    kire_emphasis_metrics met;
    kire_motion out;
    kire_error err;
    double t0 = kire_clock_seconds();
    if (kire_emphasize(m, &o, &out, &rep, &err)) {
        fprintf(stderr, "kire_bench_snap: %s: %s\n", path, err.msg);
        return 1;
    }
    double ms = (kire_clock_seconds() - t0) * 1e3;
    if (kire_emphasis_measure(&rep, &out, &met, &err)) {
        fprintf(stderr, "kire_bench_snap: %s: %s\n", path, err.msg);
        return 1;
    }
    int nmov = 0, lim = 0, over = 0, ret = 0;
    double pin = 0, pout = 0, hp95 = 0, hmax = 0, fp95 = 0, vin = 0, vout = 0;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_metrics *lm = &met.limb[l];
        lim += rep.limb[l].n_limited;
        ret += rep.limb[l].n_retimed;
        over += lm->n_over_ceiling;
        if (l < 2) {
            /* both hands' medians, weighted by their movement counts */
            if (lm->n_movements) {
                pin += lm->movement_peak_in * lm->n_movements;
                pout += lm->movement_peak_out * lm->n_movements;
                nmov += lm->n_movements;
            }
            hp95 = fmax(hp95, lm->p95_path_dev_mm);
            hmax = fmax(hmax, lm->max_path_dev_mm);
            vin = fmax(vin, lm->peak_speed_in);
            vout = fmax(vout, lm->peak_speed_out);
        } else {
            fp95 = fmax(fp95, lm->p95_path_dev_mm);
        }
    }
    collect(&rep, m->frame_time, got);
    char agree[32] = "ref";
    if (ref) snprintf(agree, sizeof agree, "%.2f / %.2f", matched(got, ref, 2.0 / 30 + 1e-9), matched(ref, got, 2.0 / 30 + 1e-9));
    const char *name = strrchr(path, '/');
    printf("| %s | %.0f | %d | %.2f -> %.2f | %.2f / %.2f | %.2f | %d / %d | %d | %.1f -> %.1f | %s | %.1f |\n", name ? name + 1 : path,
           fps, nmov, nmov ? pin / nmov : NAN, nmov ? pout / nmov : NAN, hp95, hmax, fp95, lim, ret, over, vin, vout, agree, ms);
    kire_emphasis_metrics_free(&met);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&out);
    return 0;
}

int main(int argc, char **argv)
{
    printf("# Kire snap per movement (default strength)\n\n"
           "| clip | fps | movements | time to peak in -> out | hand path p95 / max mm | foot path p95 mm | eased / re-timed "
           "| over ceiling | fastest hand m/s | boundaries vs 30 fps | ms |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    int n = argc > 1 ? argc - 1 : (int)(sizeof shared / sizeof shared[0]), bad = 0;
    static bounds ref, got;
    for (int i = 0; i < n; i++) {
        char buf[1024];
        const char *path = argv[i + 1];
        if (argc <= 1) {
            snprintf(buf, sizeof buf, "%s/%s", KIRE_SHARED_DATA, shared[i]);
            path = buf;
        }
        kire_motion m;
        kire_error err;
        if (kire_bvh_read(path, NULL, &m, &err)) {
            fprintf(stderr, "kire_bench_snap: %s\n", err.msg);
            bad = 1;
            continue;
        }
        bad |= run(path, &m, 1 / m.frame_time, NULL, &got);
        static const double rates[] = {30, 24, 120};
        for (int r = 0; r < 3; r++) {
            kire_motion rs;
            if (kire_motion_resample(&m, rates[r], &rs, &err)) {
                fprintf(stderr, "kire_bench_snap: %s\n", err.msg);
                bad = 1;
                break;
            }
            bad |= run(path, &rs, rates[r], r ? &ref : NULL, r ? &got : &ref);
            kire_motion_free(&rs);
        }
        kire_motion_free(&m);
    }
    return bad;
}
