/*
 * estimator.c — the seed's own estimator, frame by frame: the silhouette
 * (BlazePose's segmentation mask, or subtraction of the clip's
 * background), its features, the skin regions, the five tracked points
 * and their lift onto a body (kire_track_opts.estimator =
 * KIRE_ESTIMATOR_SILHOUETTE).
 */
#include "kire/error.h"
#include "kire/image.h"
#include "kire/json.h"
#include "kire/silhouette.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SKIN_FRAMES 10        /* frames the face's colour is learned from */
#define BACKGROUND_LEVEL 30   /* a pixel differs from the background by more than this (0..255) */

struct kire_sil_estimator {
    kire_sil_opts features;
    int source;               /* KIRE_SILHOUETTE_MASK or _BACKGROUND */
    double height_m;
    double size_decay;        /* per frame: how fast the body's size in pixels may shrink */
    kire_image background;
    unsigned char *mask, *tmp;
    int *work;
    size_t cap;
    kire_sil_features f;
    kire_skin_model skin;
    int skin_state;           /* 0 learning, 1 usable, -1 not used */
    kire_sil_tracker tracker;
    double height_px;         /* the body's height in pixels, 0 before the first person */
    kire_silhouette_frame sf;
};

static kire_status read_seeds(const char *path, double seeds[KIRE_SIL_POINTS][2], kire_error *err)
{
    kire_json *j;
    kire_status st = kire_json_load(path, &j, err);
    if (st) return st;
    for (int k = 0; k < KIRE_SIL_POINTS && !st; k++) {
        const kire_json *p = kire_json_get(j, kire_silhouette_point_names[k]);
        double x = kire_json_num(kire_json_at(p, 0), NAN), y = kire_json_num(kire_json_at(p, 1), NAN);
        if (!p || p->type != KIRE_JSON_ARRAY || p->n != 2 || !isfinite(x) || !isfinite(y))
            st = kire_error_set(err, KIRE_ERR_FORMAT,
                                "%s: \"%s\" must be [x, y] in pixels of the first frame (give head, left_hand, right_hand, "
                                "left_foot and right_foot)", path, kire_silhouette_point_names[k]);
        seeds[k][0] = x, seeds[k][1] = y;
    }
    kire_json_free(j);
    return st;
}

kire_status kire_sil_estimator_create(const char *path, const kire_track_opts *o, const kire_video_info *info,
                                      kire_sil_estimator **out, kire_error *err)
{
    *out = NULL;
    double seeds[KIRE_SIL_POINTS][2];
    kire_status st;
    if (o->seed_points && (st = read_seeds(o->seed_points, seeds, err))) return st;
    for (int k = 0; o->seed_points && k < KIRE_SIL_POINTS; k++)
        if (seeds[k][0] < 0 || seeds[k][1] < 0 || seeds[k][0] >= info->width || seeds[k][1] >= info->height)
            return kire_error_set(err, KIRE_ERR_ARG, "%s: \"%s\" (%g, %g) is outside the %dx%d frame", o->seed_points,
                                  kire_silhouette_point_names[k], seeds[k][0], seeds[k][1], info->width, info->height);
    if (o->silhouette == KIRE_SILHOUETTE_BACKGROUND && info->is_image)
        return kire_error_set(err, KIRE_ERR_ARG,
                              "--silhouette background learns the background from a video in which the person moves; "
                              "for a still image use --silhouette mask");
    if (o->body_height < 0 || (o->body_height > 0 && o->body_height < 0.5) || o->body_height > 3)
        return kire_error_set(err, KIRE_ERR_ARG, "the body height must be in metres, 0.5..3 (or 0 for 1.70), not %g",
                              o->body_height);
    kire_sil_estimator *e = calloc(1, sizeof *e);
    if (!e) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    kire_sil_opts_default(&e->features);
    e->source = o->silhouette;
    e->height_m = o->body_height > 0 ? o->body_height : 1.70;
    /* The size may shrink by a fifth in 3 s (crouching, stepping back); it grows at once. */
    e->size_decay = exp(log(0.8) / (3.0 * (info->fps > 0 ? info->fps : 30)));
    kire_sil_tracker_init(&e->tracker, o->seed_points ? (const double(*)[2])seeds : NULL);
    if (e->source == KIRE_SILHOUETTE_BACKGROUND &&
        (st = kire_background_estimate(path, o->start, o->end, o->progress, o->progress_user, &e->background, err))) {
        kire_sil_estimator_free(e);
        return st;
    }
    *out = e;
    return KIRE_OK;
}

void kire_sil_estimator_free(kire_sil_estimator *e)
{
    if (!e) return;
    kire_image_free(&e->background);
    kire_sil_features_free(&e->f);
    free(e->mask);
    free(e->tmp);
    free(e->work);
    free(e);
}

/* The body's extent along up (pixels): from the highest point (the head) to the lowest of the contour. */
static double extent_along(const kire_sil_features *f, double ux, double uy, double top_x, double top_y)
{
    double lo = 1e30, hi = top_x * ux + top_y * uy;
    for (int i = 0; i < f->n_contour; i++) {
        double p = f->contour[i][0] * ux + f->contour[i][1] * uy;
        if (p < lo) lo = p;
    }
    return hi - lo;
}

static kire_status make_silhouette(kire_sil_estimator *e, const kire_image *img, const float *prob, kire_error *err)
{
    const int W = img->width, H = img->height;
    size_t N = (size_t)W * H;
    if (N > e->cap) {
        free(e->mask), free(e->tmp), free(e->work);
        e->mask = malloc(N), e->tmp = malloc(N), e->work = malloc(2 * N * sizeof *e->work);
        e->cap = e->mask && e->tmp && e->work ? N : 0;
        if (!e->cap) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for the silhouette");
    }
    if (e->source == KIRE_SILHOUETTE_BACKGROUND) {
        if (e->background.width != W || e->background.height != H)
            return kire_error_set(err, KIRE_ERR_FORMAT, "the clip changes size mid-way; the background no longer fits");
        kire_background_subtract(img, &e->background, BACKGROUND_LEVEL, e->mask, e->tmp);
    } else if (prob) kire_silhouette_from_mask(prob, N, 0.5f, e->mask);
    else memset(e->mask, 0, N);
    return KIRE_OK;
}

/* This frame's candidates: the contour's maxima, then the skin regions. */
static int candidates(kire_sil_estimator *e, const kire_image *img, const kire_sil_body *b, kire_sil_candidate *c, int max)
{
    int n = 0;
    for (int i = 0; i < e->f.n_extrema && n < max; i++)
        c[n++] = (kire_sil_candidate){e->f.extrema[i].x, e->f.extrema[i].y, 0, 0, i == e->f.head};
    int n_maxima = n;
    e->sf.n_skin = 0;
    if (e->skin_state == 1) {
        const kire_sil_tracker *t = &e->tracker;
        double hx = t->pos[KIRE_SIL_HEAD][0] - 0.065 * b->height_px * b->ux,
               hy = t->pos[KIRE_SIL_HEAD][1] - 0.065 * b->height_px * b->uy;
        kire_skin_region reg[8];
        int min_area = (int)fmax(6, 0.0008 * b->height_px * b->height_px);
        int k = kire_skin_regions(&e->skin, img, e->mask, hx, hy, 0.08 * b->height_px, min_area, e->work, reg, 8);
        for (int i = 0; i < k; i++) {
            e->sf.skin[i][0] = reg[i].x, e->sf.skin[i][1] = reg[i].y;
            /* A skin region at a maximum confirms that maximum as a hand's tip; one off them is a hand of its own. */
            int at = -1;
            double best = 0.12 * b->height_px; /* a hand's length from its centre to the tip */
            for (int j = 0; j < n_maxima; j++) {
                double d = hypot(c[j].x - reg[i].x, c[j].y - reg[i].y);
                if (d < best) best = d, at = j;
            }
            if (at >= 0) c[at].near_skin = 1;
            else if (n < max) c[n++] = (kire_sil_candidate){reg[i].x, reg[i].y, 1, 0, 0};
        }
        e->sf.n_skin = k;
    }
    return n;
}

/* Which way the person faces, from how much of the face disk is skin (once the skin is known): a
 * face seen from behind is hair. Hysteresis: below 15 % away, above 40 % toward the camera. */
static void update_facing(kire_sil_estimator *e, const kire_image *img, const kire_sil_body *b)
{
    if (e->skin_state != 1 || !e->sf.found[KIRE_SIL_HEAD]) return;
    double H = b->height_px, cx = e->sf.point[KIRE_SIL_HEAD][0] - 0.065 * H * b->ux,
           cy = e->sf.point[KIRE_SIL_HEAD][1] - 0.065 * H * b->uy;
    double f = kire_skin_fraction(&e->skin, img, e->mask, cx, cy, 0.035 * H);
    if (f < 0) return;
    if (f < 0.15) e->tracker.facing = -1;
    else if (f > 0.4) e->tracker.facing = 1;
}

/* Learns the skin's colour from the face below the tracked head top, over the first frames. */
static void learn_skin(kire_sil_estimator *e, const kire_image *img, const kire_sil_body *b)
{
    if (e->skin_state || !e->sf.found[KIRE_SIL_HEAD]) return;
    double H = b->height_px;
    kire_skin_learn(&e->skin, img, e->mask, e->sf.point[KIRE_SIL_HEAD][0] - 0.065 * H * b->ux,
                    e->sf.point[KIRE_SIL_HEAD][1] - 0.065 * H * b->uy, 0.035 * H);
    if (e->skin.frames >= SKIN_FRAMES) e->skin_state = kire_skin_finish(&e->skin) ? 1 : -1;
}

kire_status kire_sil_estimator_frame(kire_sil_estimator *e, const kire_image *img, const float *prob, kire_pose_result *r,
                                     const kire_silhouette_frame **sf, kire_error *err)
{
    const int W = img->width, H = img->height;
    memset(r, 0, sizeof *r);
    *sf = NULL;
    kire_status st = make_silhouette(e, img, prob, err);
    if (st) return st;
    kire_sil_features_free(&e->f);
    st = kire_silhouette_features(e->mask, W, H, &e->features, e->work, &e->f, err);
    if (st == KIRE_ERR_NO_PERSON || (!st && e->f.area < (W * H) / 500)) return KIRE_OK; /* nobody, or a speck */
    if (st) return st;
    if (e->height_px <= 0) { /* the first person: the seeds' head to the lower foot, else the silhouette's height */
        const kire_sil_tracker *t = &e->tracker;
        double top = 1e30, bottom = -1e30;
        for (int i = 0; i < e->f.n_contour; i++) top = fmin(top, e->f.contour[i][1]), bottom = fmax(bottom, e->f.contour[i][1]);
        e->height_px = t->have_seeds ? fmax(t->seed[KIRE_SIL_LEFT_FOOT][1], t->seed[KIRE_SIL_RIGHT_FOOT][1]) - t->seed[KIRE_SIL_HEAD][1]
                                     : bottom - top;
        if (e->height_px < 10) e->height_px = fmax(10, bottom - top);
    }
    kire_sil_body b;
    kire_sil_body_frame(&e->f, e->height_px, &b);
    kire_sil_candidate c[32];
    int n = candidates(e, img, &b, c, 32);
    kire_sil_tracker_step(&e->tracker, &b, c, n, e->sf.point, e->sf.found);
    learn_skin(e, img, &b);
    update_facing(e, img, &b);
    kire_sil_lift(&b, e->tracker.facing, e->sf.point, e->sf.found, e->height_m, r);
    /* The body's size: from the head to the lowest point, shrinking slowly, growing at once. */
    if (e->sf.found[KIRE_SIL_HEAD]) {
        double ext = extent_along(&e->f, b.ux, b.uy, e->sf.point[KIRE_SIL_HEAD][0], e->sf.point[KIRE_SIL_HEAD][1]);
        e->height_px = fmax(ext, e->height_px * e->size_decay);
    }
    kire_silhouette_frame *s = &e->sf;
    s->width = W, s->height = H, s->mask = e->mask;
    s->cx = e->f.cx, s->cy = e->f.cy, s->axis_angle = e->f.axis_angle;
    s->axis_major = e->f.axis_major, s->axis_minor = e->f.axis_minor;
    s->n_contour = e->f.n_contour, s->contour = (const int(*)[2])e->f.contour;
    s->n_maxima = e->f.n_extrema;
    for (int i = 0; i < e->f.n_extrema; i++) s->maxima[i][0] = e->f.extrema[i].x, s->maxima[i][1] = e->f.extrema[i].y;
    *sf = s;
    return KIRE_OK;
}
