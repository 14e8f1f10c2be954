/*
 * draw.c — the silhouette estimator's features kept per frame and drawn
 * over a picture, as the seed's figures show them (kire convert --overlay,
 * the thumbnails of kire blocks --plot).
 */
#include "kire/image.h"
#include "kire/silhouette.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_silhouette_track_free(kire_silhouette_track *t)
{
    for (int i = 0; i < t->n_frames; i++) free((void *)t->frame[i].contour);
    free(t->frame);
    free(t->time);
    memset(t, 0, sizeof *t);
}

kire_status kire_silhouette_track_add(kire_silhouette_track *t, double time, const kire_silhouette_frame *f, kire_error *err)
{
    if (t->n_frames == t->capacity) {
        int cap = t->capacity ? 2 * t->capacity : 256;
        kire_silhouette_frame *fr = realloc(t->frame, (size_t)cap * sizeof *fr);
        if (fr) t->frame = fr;
        double *tm = realloc(t->time, (size_t)cap * sizeof *tm);
        if (tm) t->time = tm;
        if (!fr || !tm) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory keeping the silhouettes");
        t->capacity = cap;
    }
    kire_silhouette_frame c;
    memset(&c, 0, sizeof c);
    if (f) {
        c = *f;
        c.mask = NULL;
        c.n_contour = (f->n_contour + 1) / 2;
        int (*pts)[2] = malloc((size_t)(c.n_contour ? c.n_contour : 1) * sizeof *pts);
        if (!pts) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory keeping the silhouettes");
        for (int i = 0; i < c.n_contour; i++) pts[i][0] = f->contour[2 * i][0], pts[i][1] = f->contour[2 * i][1];
        c.contour = (const int(*)[2])pts;
    }
    t->time[t->n_frames] = time;
    t->frame[t->n_frames++] = c;
    return KIRE_OK;
}

const kire_silhouette_frame *kire_silhouette_track_at(const kire_silhouette_track *t, double time)
{
    if (!t->n_frames) return NULL;
    int lo = 0, hi = t->n_frames - 1;
    while (lo < hi) { /* the first frame at or after time */
        int mid = (lo + hi) / 2;
        if (t->time[mid] < time) lo = mid + 1;
        else hi = mid;
    }
    if (lo > 0 && fabs(t->time[lo - 1] - time) < fabs(t->time[lo] - time)) lo--;
    double step = t->n_frames > 1 ? (t->time[t->n_frames - 1] - t->time[0]) / (t->n_frames - 1) : 1;
    if (fabs(t->time[lo] - time) > 0.5 * step + 1e-6 || !t->frame[lo].n_contour) return NULL;
    return &t->frame[lo];
}

static void ring(kire_image *img, float x, float y, float r, float w, const uint8_t c[3])
{
    for (int i = 0; i < 16; i++) {
        double a = i * M_PI / 8, b = (i + 1) * M_PI / 8;
        kire_draw_line(img, x + r * (float)cos(a), y + r * (float)sin(a), x + r * (float)cos(b), y + r * (float)sin(b), w, c);
    }
}

void kire_draw_silhouette(kire_image *img, const kire_silhouette_frame *f, float line_scale)
{
    static const uint8_t contour_c[3] = {255, 230, 40}, axis_c[3] = {80, 255, 120}, max_c[3] = {255, 60, 60},
                         skin_c[3] = {255, 120, 200}, point_c[3][3] = {{255, 255, 255}, {255, 140, 0}, {0, 170, 255}};
    if (!f || f->n_contour < 2) return;
    float s = (float)fmax(1, img->height / 480.0) * line_scale;
    for (int i = 0; i < f->n_contour; i++) {
        const int *a = f->contour[i], *b = f->contour[(i + 1) % f->n_contour];
        if (abs(a[0] - b[0]) + abs(a[1] - b[1]) <= 4) kire_draw_line(img, (float)a[0], (float)a[1], (float)b[0], (float)b[1], 1.5f * s, contour_c);
    }
    float ax = (float)cos(f->axis_angle), ay = (float)sin(f->axis_angle), L = (float)(2 * f->axis_major);
    kire_draw_line(img, (float)f->cx - L * ax, (float)f->cy - L * ay, (float)f->cx + L * ax, (float)f->cy + L * ay, 1.5f * s, axis_c);
    kire_draw_disc(img, (float)f->cx, (float)f->cy, 4 * s, axis_c);
    for (int i = 0; i < f->n_maxima; i++) ring(img, f->maxima[i][0], f->maxima[i][1], 7 * s, 1.5f * s, max_c);
    for (int i = 0; i < f->n_skin; i++) ring(img, f->skin[i][0], f->skin[i][1], 5 * s, 2.5f * s, skin_c);
    for (int k = 0; k < KIRE_SIL_POINTS; k++) {
        const uint8_t *c = point_c[k == KIRE_SIL_HEAD ? 0 : (k == KIRE_SIL_LEFT_HAND || k == KIRE_SIL_LEFT_FOOT) ? 1 : 2];
        if (f->found[k]) kire_draw_disc(img, f->point[k][0], f->point[k][1], 5 * s, c);
        else ring(img, f->point[k][0], f->point[k][1], 5 * s, 2 * s, c);
    }
}
