/*
 * score.c — the silhouette estimator's feature points against a rendered
 * clip's truth (kire render-demo --truth): the head top, hand tips and toe
 * tips in pixels, next to BlazePose's, for the tests and the benchmark
 * (issue 16's 25 px target).
 */
#include "kire/error.h"
#include "kire/json.h"
#include "kire/landmarks.h"
#include "kire/silhouette.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct scorer {
    const kire_json *frames;
    int idx[5], hips, neck;
    double within;
    kire_sil_truth_score *s;
} scorer;

static double truth_px(const kire_json *px, int j, int c)
{
    return kire_json_num(kire_json_at(kire_json_at(px, (size_t)j), (size_t)c), NAN);
}

static void count(kire_sil_truth_score *s, int kind, int w, double d, double within)
{
    s->out[kind][w]++;
    s->hit[kind][w] += d <= within;
    s->mean_px[kind][w] += fmin(d, 1000);
}

static kire_status on_frame(void *user, const kire_track_frame *tf, kire_error *err)
{
    (void)err;
    scorer *c = user;
    const kire_silhouette_frame *f = tf->silhouette;
    const kire_json *px = kire_json_get(kire_json_at(c->frames, (size_t)tf->index), "pixels");
    if (!px || !tf->result->present) return KIRE_OK; /* nobody found, or past the truth's end */
    static const int bp[5] = {-1, KIRE_LM_LEFT_INDEX, KIRE_LM_RIGHT_INDEX, KIRE_LM_LEFT_FOOT_INDEX, KIRE_LM_RIGHT_FOOT_INDEX};
    c->s->frames[f ? 0 : 2]++;
    if (f) c->s->frames[1]++;
    double ax = truth_px(px, c->hips, 0), ay = truth_px(px, c->hips, 1), ux = truth_px(px, c->neck, 0) - ax,
           uy = truth_px(px, c->neck, 1) - ay;
    for (int w = 0; w < 5; w++) {
        double x = truth_px(px, c->idx[w], 0), y = truth_px(px, c->idx[w], 1);
        double t = ((x - ax) * ux + (y - ay) * uy) / fmax(1e-9, ux * ux + uy * uy);
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        if ((w == 1 || w == 2) && hypot(x - (ax + t * ux), y - (ay + t * uy)) < 60) continue; /* in front of the trunk */
        if (f) {
            double best = 1e9;
            for (int e = 0; e < f->n_maxima; e++) best = fmin(best, hypot(f->maxima[e][0] - x, f->maxima[e][1] - y));
            count(c->s, 0, w, best, c->within);
            count(c->s, 1, w, hypot(f->point[w][0] - x, f->point[w][1] - y), c->within);
        } else if (bp[w] >= 0) {
            const float *l = tf->result->image[bp[w]];
            count(c->s, 2, w, hypot(l[0] - x, l[1] - y), c->within);
        }
    }
    return KIRE_OK;
}

kire_status kire_silhouette_score_clip(const char *video, const char *truth_json, const kire_track_opts *track, double within_px,
                                       kire_sil_truth_score *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    kire_json *tj;
    kire_status st = kire_json_load(truth_json, &tj, err);
    if (st) return st;
    scorer c;
    memset(&c, 0, sizeof c);
    c.frames = kire_json_get(tj, "frames");
    c.within = within_px;
    c.s = out;
    const kire_json *names = kire_json_get(tj, "joint_names");
    static const char *const want[5] = {"HeadTop", "LeftHandTip", "RightHandTip", "LeftToeTip", "RightToeTip"};
    int found = 0;
    c.hips = c.neck = -1;
    for (size_t k = 0; names && k < names->n; k++) {
        const char *n = names->child[k].string ? names->child[k].string : "";
        for (int w = 0; w < 5; w++)
            if (!strcmp(n, want[w])) c.idx[w] = (int)k, found++;
        if (!strcmp(n, "Hips")) c.hips = (int)k;
        if (!strcmp(n, "Neck")) c.neck = (int)k;
    }
    if (!c.frames || found != 5 || c.hips < 0 || c.neck < 0) {
        kire_json_free(tj);
        return kire_error_set(err, KIRE_ERR_FORMAT, "%s is not a kire render-demo truth file with the tips", truth_json);
    }
    kire_track_opts o;
    if (track) o = *track;
    else kire_track_opts_default(&o);
    o.on_frame = on_frame;
    o.frame_user = &c;
    o.landmarks_out = NULL;
    o.estimator = KIRE_ESTIMATOR_SILHOUETTE;
    st = kire_track_video(video, &o, NULL, NULL, err);
    o.estimator = KIRE_ESTIMATOR_BLAZEPOSE;
    o.pose.enable_segmentation = 0;
    if (!st) st = kire_track_video(video, &o, NULL, NULL, err);
    for (int k = 0; k < 3; k++)
        for (int w = 0; w < 5; w++)
            if (out->out[k][w]) out->mean_px[k][w] /= out->out[k][w];
    kire_json_free(tj);
    return st;
}
