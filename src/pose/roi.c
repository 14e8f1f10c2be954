/*
 * roi.c — regions of interest: from two keypoints to a rotated square,
 * aspect padding, and the rotated crop into a model's input tensor.
 */
#include "pose_internal.h"

#include <math.h>

static float normalize_radians(float a)
{
    return a - 2.0f * (float)M_PI * floorf((a + (float)M_PI) / (2.0f * (float)M_PI));
}

kire_rect pose_roi_from_points(float x0, float y0, float x1, float y1, float scale)
{
    kire_rect r;
    float dx = x1 - x0, dy = y1 - y0;
    float side = 2.0f * sqrtf(dx * dx + dy * dy);
    r.cx = x0;
    r.cy = y0;
    r.w = r.h = side * scale;
    r.angle = normalize_radians((float)M_PI / 2.0f - atan2f(-dy, dx));
    return r;
}

void pose_pad_roi(kire_rect *r, float pad[4])
{
    const float tensor_aspect = 1.0f;
    float roi_aspect = r->h / r->w;
    float hp = 0, vp = 0;
    if (tensor_aspect > roi_aspect) {
        vp = (1.0f - roi_aspect / tensor_aspect) / 2.0f;
        r->h = r->w * tensor_aspect;
    } else {
        hp = (1.0f - tensor_aspect / roi_aspect) / 2.0f;
        r->w = r->h / tensor_aspect;
    }
    pad[0] = hp;
    pad[1] = vp;
    pad[2] = hp;
    pad[3] = vp;
}

void pose_crop(const kire_image *img, const kire_rect *r, int n, kire_border border, float scale, float offset,
               uint8_t *scratch, float *tensor)
{
    double c = cos(r->angle), s = sin(r->angle);
    /* Tensor (j, i) samples centre + (j/n - 0.5) w (c, s) + (i/n - 0.5) h (-s, c). */
    double a[6];
    a[0] = r->w * c / n;
    a[1] = -r->h * s / n;
    a[2] = r->cx - 0.5 * r->w * c + 0.5 * r->h * s;
    a[3] = r->w * s / n;
    a[4] = r->h * c / n;
    a[5] = r->cy - 0.5 * r->w * s - 0.5 * r->h * c;
    kire_warp_affine_rgb(img, a, n, n, border, scratch);
    size_t total = (size_t)n * n * 3;
    for (size_t i = 0; i < total; i++) tensor[i] = scratch[i] * scale + offset;
}
