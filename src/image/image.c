/* image.c — RGB image allocation, rotation, and OpenCV-compatible warping. */
#include "kire/image.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

kire_status kire_image_alloc(kire_image *img, int width, int height, kire_error *err)
{
    img->data = NULL;
    img->width = img->height = img->stride = 0;
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "image size %dx%d is out of range (1..16384)", width, height);
    img->stride = 3 * width;
    img->data = malloc((size_t)img->stride * (size_t)height);
    if (!img->data) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for a %dx%d image", width, height);
    img->width = width;
    img->height = height;
    return KIRE_OK;
}

void kire_image_free(kire_image *img)
{
    if (!img) return;
    free(img->data);
    img->data = NULL;
    img->width = img->height = img->stride = 0;
}

kire_status kire_image_rotate(const kire_image *src, int deg, kire_image *dst, kire_error *err)
{
    deg = ((deg % 360) + 360) % 360;
    if (deg % 90) return kire_error_set(err, KIRE_ERR_ARG, "rotation %d is not a multiple of 90 degrees", deg);
    int w = (deg == 90 || deg == 270) ? src->height : src->width;
    int h = (deg == 90 || deg == 270) ? src->width : src->height;
    kire_status st = kire_image_alloc(dst, w, h, err);
    if (st) return st;
    for (int r = 0; r < h; r++) {
        uint8_t *o = dst->data + (size_t)r * dst->stride;
        for (int c = 0; c < w; c++) {
            int sc, sr;
            switch (deg) {
            case 90: sc = r; sr = src->height - 1 - c; break;
            case 180: sc = src->width - 1 - c; sr = src->height - 1 - r; break;
            case 270: sc = src->width - 1 - r; sr = c; break;
            default: sc = c; sr = r; break;
            }
            const uint8_t *p = src->data + (size_t)sr * src->stride + 3 * (size_t)sc;
            o[3 * c] = p[0];
            o[3 * c + 1] = p[1];
            o[3 * c + 2] = p[2];
        }
    }
    return KIRE_OK;
}

#define INTER_BITS 5
#define INTER_TAB 32
#define COEF_BITS 15

static int round_to_int(double v)
{
    if (v > INT_MAX) return INT_MAX;
    if (v < INT_MIN) return INT_MIN;
    return (int)lrint(v); /* round half to even, as cvRound */
}

void kire_warp_affine_rgb(const kire_image *src, const double a[6], int out_w, int out_h, kire_border border,
                          uint8_t *dst)
{
    const int W = src->width, H = src->height;
    for (int r = 0; r < out_h; r++) {
        for (int c = 0; c < out_w; c++) {
            int X = round_to_int((a[0] * c + a[1] * r + a[2]) * INTER_TAB);
            int Y = round_to_int((a[3] * c + a[4] * r + a[5]) * INTER_TAB);
            int sx = X >> INTER_BITS, sy = Y >> INTER_BITS;
            int fx = X & (INTER_TAB - 1), fy = Y & (INTER_TAB - 1);
            /* Weights are exact integers: (32-fx)(32-fy)*32 etc., summing to 1<<15. */
            int w00 = (INTER_TAB - fx) * (INTER_TAB - fy) * 32, w01 = fx * (INTER_TAB - fy) * 32;
            int w10 = (INTER_TAB - fx) * fy * 32, w11 = fx * fy * 32;
            uint8_t *o = dst + ((size_t)r * out_w + c) * 3;
            const uint8_t *p[4];
            static const uint8_t zero[3] = {0, 0, 0};
            int xs[2] = {sx, sx + 1}, ys[2] = {sy, sy + 1};
            for (int k = 0; k < 4; k++) {
                int xx = xs[k & 1], yy = ys[k >> 1];
                if (xx < 0 || xx >= W || yy < 0 || yy >= H) {
                    if (border == KIRE_BORDER_ZERO) {
                        p[k] = zero;
                        continue;
                    }
                    xx = xx < 0 ? 0 : (xx >= W ? W - 1 : xx);
                    yy = yy < 0 ? 0 : (yy >= H ? H - 1 : yy);
                }
                p[k] = src->data + (size_t)yy * src->stride + 3 * (size_t)xx;
            }
            for (int ch = 0; ch < 3; ch++) {
                int v = p[0][ch] * w00 + p[1][ch] * w01 + p[2][ch] * w10 + p[3][ch] * w11;
                v = (v + (1 << (COEF_BITS - 1))) >> COEF_BITS;
                o[ch] = (uint8_t)(v > 255 ? 255 : v);
            }
        }
    }
}
