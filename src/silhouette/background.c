/*
 * background.c — the seed's silhouette without a learned model: a
 * background estimated from the clip (per-pixel median of frames spread
 * over it; a still camera and a person who moves about), and the pixels
 * that differ from it.
 */
#include "kire/clock.h"
#include "kire/error.h"
#include "kire/image.h"
#include "kire/silhouette.h"
#include "kire/video.h"

#include <stdlib.h>
#include <string.h>

#define SAMPLES 25

static int cmp_u8(const void *a, const void *b) { return *(const uint8_t *)a - *(const uint8_t *)b; }

/* bg = the per-pixel, per-channel median of n packed RGB frames of bg's size (n <= 2 * SAMPLES). */
static void median_image(const uint8_t *frames, int n, kire_image *bg)
{
    const int W = bg->width, H = bg->height;
    const size_t plane = (size_t)W * H * 3;
    uint8_t vals[2 * SAMPLES];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < 3; c++) {
                size_t o = ((size_t)y * W + x) * 3 + c;
                for (int i = 0; i < n; i++) vals[i] = frames[i * plane + o];
                qsort(vals, (size_t)n, 1, cmp_u8);
                bg->data[(size_t)y * bg->stride + 3 * x + c] = vals[n / 2];
            }
}

kire_status kire_background_estimate(const char *video, double start, double end, kire_progress_fn progress, void *user,
                                     kire_image *bg, kire_error *err)
{
    memset(bg, 0, sizeof *bg);
    kire_video *v;
    kire_status st = kire_video_open(video, &v, err);
    if (st) return st;
    const kire_video_info *info = kire_video_get_info(v);
    const int W = info->width, H = info->height;
    size_t plane = (size_t)W * H * 3;
    uint8_t *keep = NULL;
    int n = 0, cap = 0;
    /* The step from the expected length when known, so that about SAMPLES frames are kept. */
    double span = (end > 0 ? end : info->duration) - start;
    int64_t every = info->fps > 0 && span > 0 ? (int64_t)(span * info->fps / SAMPLES) : 1, seen = 0;
    if (every < 1) every = 1;
    if (start > 0 && (st = kire_video_seek(v, start, err))) goto done;
    double t0 = kire_clock_seconds();
    /* Keep every 'every'-th frame; when 2*SAMPLES are kept, drop every other and double the step. */
    for (;;) {
        const kire_image *f;
        double t;
        int got;
        if ((st = kire_video_next(v, &f, &t, &got, err))) goto done;
        if (!got || (end > 0 && t >= end)) break;
        if (progress) {
            kire_progress p = {"background", seen + 1, span > 0 && info->fps > 0 ? (int64_t)(span * info->fps) : 0,
                               kire_clock_seconds() - t0, t};
            if (progress(user, &p)) {
                st = kire_error_set(err, KIRE_ERR_INTERRUPTED, "interrupted while learning the background; nothing was written");
                goto done;
            }
        }
        if (seen++ % every) continue;
        if (n == 2 * SAMPLES) {
            for (int i = 1; i < SAMPLES; i++) memcpy(keep + i * plane, keep + 2 * i * plane, plane);
            n = SAMPLES;
            every *= 2;
            if ((seen - 1) % every) continue;
        }
        if (n == cap) {
            uint8_t *k = realloc(keep, plane * (size_t)(cap + 8));
            if (!k) {
                st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for the background's frames");
                goto done;
            }
            keep = k, cap += 8;
        }
        for (int r = 0; r < H; r++) memcpy(keep + n * plane + (size_t)r * W * 3, f->data + (size_t)r * f->stride, (size_t)W * 3);
        n++;
    }
    if (!n) {
        st = kire_error_set(err, KIRE_ERR_FORMAT, "%s has no decodable frames for the background", video);
        goto done;
    }
    if ((st = kire_image_alloc(bg, W, H, err))) goto done;
    median_image(keep, n, bg);
done:
    free(keep);
    kire_video_close(v);
    if (st) kire_image_free(bg);
    return st;
}

void kire_background_subtract(const kire_image *img, const kire_image *bg, int threshold, unsigned char *mask,
                              unsigned char *tmp)
{
    const int W = img->width, H = img->height;
    for (int y = 0; y < H; y++) {
        const uint8_t *p = img->data + (size_t)y * img->stride, *q = bg->data + (size_t)y * bg->stride;
        for (int x = 0; x < W; x++) {
            int d = 0;
            for (int c = 0; c < 3; c++) {
                int e = abs(p[3 * x + c] - q[3 * x + c]);
                if (e > d) d = e;
            }
            tmp[(size_t)y * W + x] = d > threshold;
        }
    }
    /* 3x3 majority: specks go, small holes close. */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int on = 0, all = 0;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int X = x + dx, Y = y + dy;
                    if (X < 0 || Y < 0 || X >= W || Y >= H) continue;
                    on += tmp[(size_t)Y * W + X], all++;
                }
            mask[(size_t)y * W + x] = 2 * on > all;
        }
}
