/*
 * features.c — the seed's silhouette features (stage 2 of the seed method):
 * the person's region (the largest 8-connected one), its centroid and
 * principal axis from the first and second moments, its outer contour by
 * Moore-neighbour tracing, and the local maxima of the contour's distance
 * from the centroid, kept by prominence: the parts that stick out.
 */
#include "kire/silhouette.h"
#include "kire/error.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_sil_opts_default(kire_sil_opts *o)
{
    o->smooth_px = 5;
    o->prominence = 0.08;
    o->min_separation = 0.03;
    o->keep_largest = 1;
    o->head_weight = 0.5;
}

void kire_silhouette_from_mask(const float *prob, size_t n, float threshold, unsigned char *mask)
{
    for (size_t i = 0; i < n; i++) mask[i] = prob[i] > threshold;
}

void kire_sil_features_free(kire_sil_features *f)
{
    free(f->contour);
    memset(f, 0, sizeof *f);
}

/* Clockwise on screen (y down): E, SE, S, SW, W, NW, N, NE. */
static const int DX[8] = {1, 1, 0, -1, -1, -1, 0, 1}, DY[8] = {0, 1, 1, 1, 0, -1, -1, -1};

/* Labels the 8-connected regions of mask into label[] (1, 2, ...); returns the label of
 * the largest (0 when empty); stack holds width*height ints. */
static int largest_region(const unsigned char *mask, int W, int H, int *label, int *stack, int *area)
{
    memset(label, 0, (size_t)W * H * sizeof *label);
    int next = 0, best = 0, best_n = 0;
    for (int i = 0; i < W * H; i++) {
        if (!mask[i] || label[i]) continue;
        int n = 0, top = 0;
        label[i] = ++next;
        stack[top++] = i;
        while (top) {
            int p = stack[--top], x = p % W, y = p / W;
            n++;
            for (int d = 0; d < 8; d++) {
                int qx = x + DX[d], qy = y + DY[d];
                if (qx < 0 || qy < 0 || qx >= W || qy >= H) continue;
                int q = qy * W + qx;
                if (mask[q] && !label[q]) {
                    label[q] = next;
                    stack[top++] = q;
                }
            }
        }
        if (n > best_n) best_n = n, best = next;
    }
    *area = best_n;
    return best;
}

/* Moore-neighbour tracing of the outer boundary of region lab from its top-left pixel. */
static kire_status trace(const int *label, int W, int H, int lab, int start, kire_sil_features *f, kire_error *err)
{
    int cap = 1024, n = 0, x = start % W, y = start / W, sx = x, sy = y, dir = 0, first_dir = -1;
    f->contour = malloc((size_t)cap * sizeof *f->contour);
    if (!f->contour) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for a contour");
    const long limit = 4L * W * H + 8;
    for (long step = 0; step < limit; step++) {
        if (n == cap) {
            int (*grown)[2] = realloc(f->contour, (size_t)(cap *= 2) * sizeof *f->contour);
            if (!grown) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for a contour");
            f->contour = grown;
        }
        f->contour[n][0] = x;
        f->contour[n][1] = y;
        n++;
        int found = -1;
        for (int k = 0; k < 8 && found < 0; k++) { /* from 90 degrees left of the way we came, clockwise */
            int d = (dir + 6 + k) % 8, qx = x + DX[d], qy = y + DY[d];
            if (qx >= 0 && qy >= 0 && qx < W && qy < H && label[qy * W + qx] == lab) found = d;
        }
        if (found < 0) break; /* a single pixel */
        if (first_dir < 0) first_dir = found;
        else if (x == sx && y == sy && found == first_dir) { /* back at the start, leaving as at first */
            n--;
            break;
        }
        x += DX[found];
        y += DY[found];
        dir = found;
    }
    f->n_contour = n;
    return KIRE_OK;
}

/* The centroid and the principal axis from the region's moments. */
static void moments(const int *label, int W, int H, int lab, kire_sil_features *f)
{
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, n = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            if (label[y * W + x] == lab) {
                sx += x, sy += y, sxx += (double)x * x, syy += (double)y * y, sxy += (double)x * y;
                n++;
            }
    f->cx = sx / n;
    f->cy = sy / n;
    double mxx = sxx / n - f->cx * f->cx, myy = syy / n - f->cy * f->cy, mxy = sxy / n - f->cx * f->cy;
    f->axis_angle = 0.5 * atan2(2 * mxy, mxx - myy);
    double mean = 0.5 * (mxx + myy), half = sqrt(0.25 * (mxx - myy) * (mxx - myy) + mxy * mxy);
    f->axis_major = sqrt(fmax(0, mean + half));
    f->axis_minor = sqrt(fmax(0, mean - half));
}

/* Prominence of the maximum at i of the circular curve d[n]: how far it rises above the
 * higher of the lowest points between it and a higher point on either side. */
static double prominence(const double *d, int n, int i)
{
    double lows[2];
    for (int side = 0; side < 2; side++) {
        double low = d[i];
        int higher = 0;
        for (int k = 1; k < n; k++) {
            double v = d[((i + (side ? k : -k)) % n + n) % n];
            if (v > d[i]) {
                higher = 1;
                break;
            }
            if (v < low) low = v;
        }
        lows[side] = higher ? low : -1; /* the global maximum: no higher point */
    }
    double base = fmax(lows[0], lows[1]);
    if (base < 0) { /* the highest point: against the curve's minimum */
        base = d[0];
        for (int k = 1; k < n; k++) base = fmin(base, d[k]);
    }
    return d[i] - base;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The curve along the contour (distance from the centroid, plus head_weight times the distance from
 * the head top at contour index top), smoothed, and its prominent maxima. */
static kire_status extrema(const kire_sil_opts *o, kire_sil_features *f, int top, kire_error *err)
{
    const int n = f->n_contour;
    double *raw = malloc((size_t)n * 3 * sizeof *raw);
    if (!raw) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for the contour curve");
    double *d = raw + n, *sorted = raw + 2 * (size_t)n;
    const double hx = f->contour[top][0], hy = f->contour[top][1];
    for (int i = 0; i < n; i++)
        raw[i] = hypot(f->contour[i][0] - f->cx, f->contour[i][1] - f->cy) +
                 o->head_weight * hypot(f->contour[i][0] - hx, f->contour[i][1] - hy);
    int w = (int)fmax(0, floor(o->smooth_px / 2)); /* a moving average, circular */
    double sum = 0;
    for (int k = -w; k <= w; k++) sum += raw[((k % n) + n) % n];
    for (int i = 0; i < n; i++) {
        d[i] = sum / (2 * w + 1);
        sum += raw[(i + w + 1) % n] - raw[((i - w) % n + n) % n];
    }
    memcpy(sorted, d, (size_t)n * sizeof *d);
    qsort(sorted, (size_t)n, sizeof *sorted, cmp_double);
    double need = o->prominence * sorted[n / 2];
    int sep = (int)ceil(o->min_separation * n);
    f->n_extrema = 0;
    /* Candidates: local maxima (a plateau counts once, at its first point). */
    for (int i = 0; i < n && n >= 3; i++) {
        double prev = d[(i + n - 1) % n], next = d[(i + 1) % n];
        if (!(d[i] > prev && d[i] >= next)) continue;
        double p = prominence(d, n, i);
        if (p < need) continue;
        int clash = -1; /* a kept one too close: the more prominent stays */
        for (int e = 0; e < f->n_extrema && clash < 0; e++) {
            int gap = abs(f->extrema[e].contour_index - i);
            if ((gap < n - gap ? gap : n - gap) < sep) clash = e;
        }
        kire_sil_extremum x = {(float)f->contour[i][0], (float)f->contour[i][1], (float)d[i], (float)p, i};
        if (clash >= 0) {
            if (p > f->extrema[clash].prominence) f->extrema[clash] = x;
            continue;
        }
        if (f->n_extrema < KIRE_SIL_MAX_EXTREMA) f->extrema[f->n_extrema++] = x;
        else {
            int weakest = 0;
            for (int e = 1; e < f->n_extrema; e++)
                if (f->extrema[e].prominence < f->extrema[weakest].prominence) weakest = e;
            if (p > f->extrema[weakest].prominence) f->extrema[weakest] = x;
        }
    }
    free(raw);
    /* Largest first. */
    for (int a = 1; a < f->n_extrema; a++)
        for (int b = a; b > 0 && f->extrema[b].prominence > f->extrema[b - 1].prominence; b--) {
            kire_sil_extremum t = f->extrema[b];
            f->extrema[b] = f->extrema[b - 1];
            f->extrema[b - 1] = t;
        }
    return KIRE_OK;
}

/* With the head-top term the head top is the curve's minimum, not a maximum: it is kept as one of
 * its own, in place of any maximum beside it (the sides of the head), ranked by its distance from
 * the centroid. */
static void add_head_top(const kire_sil_opts *o, kire_sil_features *f, int top)
{
    const int n = f->n_contour, sep = (int)ceil(o->min_separation * n);
    int kept = 0;
    for (int e = 0; e < f->n_extrema; e++) {
        int gap = abs(f->extrema[e].contour_index - top);
        if ((gap < n - gap ? gap : n - gap) >= sep) f->extrema[kept++] = f->extrema[e];
    }
    f->n_extrema = kept;
    float d = (float)hypot(f->contour[top][0] - f->cx, f->contour[top][1] - f->cy);
    kire_sil_extremum x = {(float)f->contour[top][0], (float)f->contour[top][1], d, d, top};
    if (f->n_extrema == KIRE_SIL_MAX_EXTREMA) f->n_extrema--;
    int b = f->n_extrema++;
    for (; b > 0 && f->extrema[b - 1].prominence < x.prominence; b--) f->extrema[b] = f->extrema[b - 1];
    f->extrema[b] = x;
}

kire_status kire_silhouette_features(const unsigned char *mask, int width, int height, const kire_sil_opts *opts,
                                     int *work, kire_sil_features *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    out->head = -1;
    if (!mask || width < 3 || height < 3 || (long)width * height > 64L * 1024 * 1024)
        return kire_error_set(err, KIRE_ERR_ARG, "a silhouette of %dx%d pixels (3x3 to 64 Mpx)", width, height);
    kire_sil_opts o;
    if (opts) o = *opts;
    else kire_sil_opts_default(&o);
    const size_t N = (size_t)width * height;
    int *own = work ? NULL : malloc(2 * N * sizeof *own), *label = work ? work : own, *stack = label ? label + N : NULL;
    kire_status st = KIRE_OK;
    if (!label) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for a %dx%d silhouette", width, height);
        goto done;
    }
    int area, lab = largest_region(mask, width, height, label, stack, &area);
    if (!o.keep_largest) { /* every region counts: one label for all */
        area = 0;
        for (size_t i = 0; i < N; i++) area += (label[i] = mask[i] ? 1 : 0);
        lab = area ? 1 : 0;
    }
    if (!lab) {
        st = kire_error_set(err, KIRE_ERR_NO_PERSON, "the silhouette is empty: no person in this frame");
        goto done;
    }
    out->area = area;
    moments(label, width, height, lab, out);
    size_t start = 0;
    while (label[start] != lab) start++;
    if ((st = trace(label, width, height, lab, (int)start, out, err))) goto done;
    /* Up: of the principal axis and its normal, both ways, the direction nearest the image's up (a
     * T-pose's axis may lie across the arms). The head top: the contour point farthest up. */
    double ux = 0, uy = 0, ca = cos(out->axis_angle), sa = sin(out->axis_angle);
    const double cand[4][2] = {{ca, sa}, {-ca, -sa}, {-sa, ca}, {sa, -ca}};
    for (int k = 0; k < 4; k++)
        if (k == 0 || cand[k][1] < uy) ux = cand[k][0], uy = cand[k][1];
    int top = 0;
    for (int i = 1; i < out->n_contour; i++)
        if (out->contour[i][0] * ux + out->contour[i][1] * uy > out->contour[top][0] * ux + out->contour[top][1] * uy) top = i;
    if ((st = extrema(&o, out, top, err))) goto done;
    if (o.head_weight > 0) add_head_top(&o, out, top);
    /* The head: the maximum farthest up. */
    double best = -1e30;
    for (int e = 0; e < out->n_extrema; e++) {
        double along = (out->extrema[e].x - out->cx) * ux + (out->extrema[e].y - out->cy) * uy;
        if (along > best) best = along, out->head = e;
    }
done:
    free(own);
    if (st) kire_sil_features_free(out), out->head = -1;
    return st;
}
