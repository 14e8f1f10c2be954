/*
 * score.c — the silhouette's feature points against a rendered clip's
 * truth (kire render-demo --truth): the head top, hand tips and toe tips
 * in pixels, for the tests and the benchmark (issue 16's 25 px target).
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
    unsigned char *mask;
    int *work;
    size_t cap;
    kire_sil_truth_score *s;
} scorer;

static double truth_px(const kire_json *px, int j, int c)
{
    return kire_json_num(kire_json_at(kire_json_at(px, (size_t)j), (size_t)c), NAN);
}

static kire_status on_frame(void *user, const kire_track_frame *tf, kire_error *err)
{
    scorer *c = user;
    const int W = tf->image->width, H = tf->image->height;
    const kire_json *px = kire_json_get(kire_json_at(c->frames, (size_t)tf->index), "pixels");
    if (!tf->result->mask || !px) return KIRE_OK; /* nobody found, or past the truth's end */
    if ((size_t)W * H > c->cap) {
        free(c->mask);
        free(c->work);
        c->cap = (size_t)W * H;
        c->mask = malloc(c->cap);
        c->work = malloc(2 * c->cap * sizeof *c->work);
        if (!c->mask || !c->work) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    kire_silhouette_from_mask(tf->result->mask, (size_t)W * H, 0.5f, c->mask);
    kire_sil_features f;
    kire_status st = kire_silhouette_features(c->mask, W, H, NULL, c->work, &f, err);
    if (st == KIRE_ERR_NO_PERSON) return KIRE_OK;
    if (st) return st;
    c->s->frames++;
    double ax = truth_px(px, c->hips, 0), ay = truth_px(px, c->hips, 1), ux = truth_px(px, c->neck, 0) - ax,
           uy = truth_px(px, c->neck, 1) - ay;
    for (int w = 0; w < 5; w++) {
        double x = truth_px(px, c->idx[w], 0), y = truth_px(px, c->idx[w], 1);
        double t = ((x - ax) * ux + (y - ay) * uy) / fmax(1e-9, ux * ux + uy * uy);
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        if ((w == 1 || w == 2) && hypot(x - (ax + t * ux), y - (ay + t * uy)) < 60) continue; /* in front of the trunk */
        double best = 1e9;
        for (int e = 0; e < f.n_extrema; e++) best = fmin(best, hypot(f.extrema[e].x - x, f.extrema[e].y - y));
        c->s->out[w]++;
        c->s->hit[w] += best <= c->within;
        c->s->mean_px[w] += fmin(best, 1000);
    }
    kire_sil_features_free(&f);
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
    o.pose.enable_segmentation = 1;
    o.on_frame = on_frame;
    o.frame_user = &c;
    st = kire_track_video(video, &o, NULL, NULL, err);
    for (int w = 0; w < 5; w++)
        if (out->out[w]) out->mean_px[w] /= out->out[w];
    free(c.mask);
    free(c.work);
    kire_json_free(tj);
    return st;
}
