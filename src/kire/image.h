/*
 * kire/image.h — 8-bit RGB images and the resampling the pose pipeline uses.
 *
 * Pixel (c, r) has its centre at the continuous coordinate (c, r) (OpenCV's
 * convention, which MediaPipe's crops rely on). Rows are top to bottom,
 * 3 bytes per pixel in R, G, B order.
 */
#ifndef KIRE_IMAGE_H
#define KIRE_IMAGE_H

#include "kire.h"

#include <stddef.h>
#include <stdint.h>

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

kire_status kire_image_alloc(kire_image *img, int width, int height, kire_error *err);

/* Rotates src clockwise by degrees (0, 90, 180 or 270) into dst (allocated). */
kire_status kire_image_rotate(const kire_image *src, int degrees_cw, kire_image *dst, kire_error *err);

typedef enum kire_border {
    KIRE_BORDER_ZERO = 0,       /* outside pixels are black */
    KIRE_BORDER_REPLICATE = 1   /* outside pixels copy the nearest edge pixel */
} kire_border;

/*
 * Affine resampling as OpenCV's 8-bit bilinear warp does it: for output
 * pixel (c, r) the source point is (a[0]c + a[1]r + a[2], a[3]c + a[4]r + a[5])
 * in source pixels, quantised to 1/32 pixel, interpolated with fixed-point
 * weights and rounded to 8 bits. dst holds out_w * out_h * 3 bytes.
 */
void kire_warp_affine_rgb(const kire_image *src, const double a[6], int out_w, int out_h, kire_border border,
                          uint8_t *dst);

/* ---- drawing (overlays) ---- */
/* A line of the given thickness (pixels) in colour rgb; clipped to the image. */
void kire_draw_line(kire_image *img, float x0, float y0, float x1, float y1, float thickness, const uint8_t rgb[3]);
/* A filled disc of radius r (pixels). */
void kire_draw_disc(kire_image *img, float x, float y, float r, const uint8_t rgb[3]);

#ifdef __cplusplus
}
#endif
#endif
