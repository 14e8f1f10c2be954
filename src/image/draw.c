/* draw.c — lines and discs on RGB images, for skeleton overlays. */
#include "kire/image.h"

#include <math.h>

void kire_draw_disc(kire_image *img, float x, float y, float r, const uint8_t rgb[3])
{
    if (!(r > 0) || !isfinite(x) || !isfinite(y)) return;
    int x0 = (int)floorf(x - r), x1 = (int)ceilf(x + r), y0 = (int)floorf(y - r), y1 = (int)ceilf(y + r);
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 >= img->width) x1 = img->width - 1;
    if (y1 >= img->height) y1 = img->height - 1;
    for (int yy = y0; yy <= y1; yy++)
        for (int xx = x0; xx <= x1; xx++) {
            float dx = xx - x, dy = yy - y;
            if (dx * dx + dy * dy > r * r) continue;
            uint8_t *p = img->data + (size_t)yy * img->stride + 3 * (size_t)xx;
            p[0] = rgb[0];
            p[1] = rgb[1];
            p[2] = rgb[2];
        }
}

void kire_draw_line(kire_image *img, float x0, float y0, float x1, float y1, float thickness, const uint8_t rgb[3])
{
    if (!isfinite(x0) || !isfinite(y0) || !isfinite(x1) || !isfinite(y1)) return;
    float dx = x1 - x0, dy = y1 - y0, L = sqrtf(dx * dx + dy * dy);
    float r = thickness * 0.5f;
    /* Skip lines entirely outside the image (and absurdly long ones). */
    if (L > 4.0f * (img->width + img->height)) return;
    int steps = (int)ceilf(L / fmaxf(r, 0.5f)) + 1;
    for (int i = 0; i <= steps; i++) {
        float t = (float)i / steps;
        kire_draw_disc(img, x0 + t * dx, y0 + t * dy, r, rgb);
    }
}
