/*
 * kire/render.h — Kire's small software renderer: a z-buffered, shaded
 * triangle rasterizer, a humanoid figure built from primitives around a
 * Kire skeleton pose (face, shirt, trousers, shoes: what BlazePose needs to
 * track a rendered person), a plain room, and the built-in demo motion.
 * It makes the demo clip and test fixtures with exact ground truth.
 *
 * Camera: pinhole, world -> camera Xc = R (Xw - pos); camera axes x right,
 * y down, z forward (image convention); pixel = f * (x/z, y/z) + (cx, cy).
 */
#ifndef KIRE_RENDER_H
#define KIRE_RENDER_H

#include "kire.h"

#include "kire/image.h"
#include "kire/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A camera at pos looking at target, Y up, horizontal field of view fov_deg. */
void kire_camera_look_at(kire_camera *c, int width, int height, double fov_deg, const double pos[3],
                         const double target[3]);

typedef struct kire_raster {
    kire_image img;        /* owned */
    float *zbuf;           /* owned, camera z per pixel */
    kire_camera cam;
    float light[3];        /* unit vector toward the light (world) */
} kire_raster;

kire_status kire_raster_init(kire_raster *r, const kire_camera *cam, kire_error *err);
void kire_raster_free(kire_raster *r);
void kire_raster_clear(kire_raster *r, const uint8_t rgb[3]);
/* A triangle in world coordinates with per-vertex normals (may be NULL: flat). */
void kire_raster_triangle(kire_raster *r, const float a[3], const float b[3], const float c[3], const float *na,
                          const float *nb, const float *nc, const uint8_t rgb[3]);

/* The room (floor at Y = 0 and a back wall) and the figure posed by frame k
 * of a motion on Kire's skeleton. */
void kire_render_room(kire_raster *r);
/* A larger room for travelling motion: the floor tiled out to `extent` m
 * around the origin and the back wall at Z = wall_z. */
void kire_render_room_sized(kire_raster *r, double wall_z, double extent);
void kire_render_figure(kire_raster *r, const kire_motion *m, const float *world_pos, const float *world_rot, int k);

/* The built-in demo motion on Kire's skeleton (a 1.7 m person): stepping,
 * swaying, a fast punch, a wave overhead, a kick. */
kire_status kire_demo_motion(double seconds, double fps, kire_motion *out, kire_error *err);

/* The default demo camera for a width x height frame. */
void kire_demo_camera(int width, int height, double angle_deg, kire_camera *cam);

#ifdef __cplusplus
}
#endif
#endif
