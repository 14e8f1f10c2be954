/*
 * raster.c — perspective triangle rasterizer: near-plane clipping,
 * perspective-correct depth, z-buffer, Gouraud-shaded Lambert lighting.
 */
#include "kire/render.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_camera_look_at(kire_camera *c, int width, int height, double fov_deg, const double pos[3],
                         const double target[3])
{
    memset(c, 0, sizeof *c);
    c->width = width;
    c->height = height;
    c->f = width / 2.0 / tan(fov_deg * M_PI / 360.0);
    c->cx = width / 2.0;
    c->cy = height / 2.0;
    memcpy(c->pos, pos, sizeof c->pos);
    double fz[3] = {target[0] - pos[0], target[1] - pos[1], target[2] - pos[2]};
    double n = sqrt(fz[0] * fz[0] + fz[1] * fz[1] + fz[2] * fz[2]);
    for (int i = 0; i < 3; i++) fz[i] /= n;
    double up[3] = {0, 1, 0};
    /* x = forward x up (right), y = forward x x (down in image) */
    double fx[3] = {fz[1] * up[2] - fz[2] * up[1], fz[2] * up[0] - fz[0] * up[2], fz[0] * up[1] - fz[1] * up[0]};
    n = sqrt(fx[0] * fx[0] + fx[1] * fx[1] + fx[2] * fx[2]);
    for (int i = 0; i < 3; i++) fx[i] /= n;
    double fy[3] = {fz[1] * fx[2] - fz[2] * fx[1], fz[2] * fx[0] - fz[0] * fx[2], fz[0] * fx[1] - fz[1] * fx[0]};
    for (int i = 0; i < 3; i++) {
        c->R[0][i] = fx[i];
        c->R[1][i] = fy[i];
        c->R[2][i] = fz[i];
    }
}

static void to_cam(const kire_camera *c, const float p[3], double o[3])
{
    double d[3] = {p[0] - c->pos[0], p[1] - c->pos[1], p[2] - c->pos[2]};
    for (int i = 0; i < 3; i++) o[i] = c->R[i][0] * d[0] + c->R[i][1] * d[1] + c->R[i][2] * d[2];
}

int kire_camera_project(const kire_camera *c, const float p[3], float px[2])
{
    double q[3];
    to_cam(c, p, q);
    if (q[2] <= 1e-6) return 0;
    px[0] = (float)(c->f * q[0] / q[2] + c->cx);
    px[1] = (float)(c->f * q[1] / q[2] + c->cy);
    return 1;
}

kire_status kire_raster_init(kire_raster *r, const kire_camera *cam, kire_error *err)
{
    memset(r, 0, sizeof *r);
    r->cam = *cam;
    kire_status st = kire_image_alloc(&r->img, cam->width, cam->height, err);
    if (st) return st;
    r->zbuf = malloc((size_t)cam->width * cam->height * sizeof(float));
    if (!r->zbuf) {
        kire_image_free(&r->img);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    float l[3] = {0.35f, 0.8f, 0.5f};
    float n = sqrtf(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    for (int i = 0; i < 3; i++) r->light[i] = l[i] / n;
    return KIRE_OK;
}

void kire_raster_free(kire_raster *r)
{
    kire_image_free(&r->img);
    free(r->zbuf);
    r->zbuf = NULL;
}

void kire_raster_clear(kire_raster *r, const uint8_t rgb[3])
{
    size_t n = (size_t)r->img.width * r->img.height;
    for (size_t i = 0; i < n; i++) {
        r->img.data[3 * i] = rgb[0];
        r->img.data[3 * i + 1] = rgb[1];
        r->img.data[3 * i + 2] = rgb[2];
        r->zbuf[i] = INFINITY;
    }
}

typedef struct cvert {
    double x, y, z; /* camera space */
    double shade;
} cvert;

#define NEAR_Z 0.05

static void raster_clipped(kire_raster *r, const cvert *v, const uint8_t rgb[3])
{
    const kire_camera *c = &r->cam;
    double sx[3], sy[3], iz[3];
    for (int i = 0; i < 3; i++) {
        iz[i] = 1.0 / v[i].z;
        sx[i] = c->f * v[i].x * iz[i] + c->cx;
        sy[i] = c->f * v[i].y * iz[i] + c->cy;
    }
    double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
    if (fabs(area) < 1e-9) return;
    int x0 = (int)floor(fmin(sx[0], fmin(sx[1], sx[2]))), x1 = (int)ceil(fmax(sx[0], fmax(sx[1], sx[2])));
    int y0 = (int)floor(fmin(sy[0], fmin(sy[1], sy[2]))), y1 = (int)ceil(fmax(sy[0], fmax(sy[1], sy[2])));
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > r->img.width - 1) x1 = r->img.width - 1;
    if (y1 > r->img.height - 1) y1 = r->img.height - 1;
    for (int py = y0; py <= y1; py++) {
        double cy = py + 0.5;
        for (int px = x0; px <= x1; px++) {
            double cx = px + 0.5;
            double w0 = ((sx[1] - cx) * (sy[2] - cy) - (sx[2] - cx) * (sy[1] - cy)) / area;
            double w1 = ((sx[2] - cx) * (sy[0] - cy) - (sx[0] - cx) * (sy[2] - cy)) / area;
            double w2 = 1 - w0 - w1;
            if (w0 < 0 || w1 < 0 || w2 < 0) continue;
            double izp = w0 * iz[0] + w1 * iz[1] + w2 * iz[2];
            float z = (float)(1.0 / izp);
            size_t idx = (size_t)py * r->img.width + px;
            if (z >= r->zbuf[idx]) continue;
            r->zbuf[idx] = z;
            double sh = (w0 * v[0].shade * iz[0] + w1 * v[1].shade * iz[1] + w2 * v[2].shade * iz[2]) / izp;
            uint8_t *p = r->img.data + (size_t)py * r->img.stride + 3 * (size_t)px;
            for (int k = 0; k < 3; k++) {
                double val = rgb[k] * sh;
                p[k] = (uint8_t)(val > 255 ? 255 : (val < 0 ? 0 : val + 0.5));
            }
        }
    }
}

static double shade_of(const kire_raster *r, const float *n, const double face[3])
{
    double nn[3];
    if (n) {
        nn[0] = n[0];
        nn[1] = n[1];
        nn[2] = n[2];
    } else {
        memcpy(nn, face, sizeof nn);
    }
    double l = sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
    if (l < 1e-12) return 0.6;
    double d = (nn[0] * r->light[0] + nn[1] * r->light[1] + nn[2] * r->light[2]) / l;
    return 0.5 + 0.5 * (d > 0 ? d : 0);
}

void kire_raster_triangle(kire_raster *r, const float a[3], const float b[3], const float c[3], const float *na,
                          const float *nb, const float *nc, const uint8_t rgb[3])
{
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double face[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    cvert v[3];
    const float *pts[3] = {a, b, c}, *ns[3] = {na, nb, nc};
    for (int i = 0; i < 3; i++) {
        double q[3];
        to_cam(&r->cam, pts[i], q);
        v[i].x = q[0];
        v[i].y = q[1];
        v[i].z = q[2];
        v[i].shade = shade_of(r, ns[i], face);
    }
    /* Clip against the near plane: keep the part with z >= NEAR_Z (0, 1 or 2 triangles). */
    cvert in[4];
    int n = 0;
    for (int i = 0; i < 3; i++) {
        const cvert *p = &v[i], *q = &v[(i + 1) % 3];
        int pin = p->z >= NEAR_Z, qin = q->z >= NEAR_Z;
        if (pin) in[n++] = *p;
        if (pin != qin) {
            double t = (NEAR_Z - p->z) / (q->z - p->z);
            cvert m = {p->x + t * (q->x - p->x), p->y + t * (q->y - p->y), NEAR_Z, p->shade + t * (q->shade - p->shade)};
            if (n < 4) in[n++] = m;
        }
    }
    if (n >= 3) raster_clipped(r, in, rgb);
    if (n == 4) {
        cvert t2[3] = {in[0], in[2], in[3]};
        raster_clipped(r, t2, rgb);
    }
}
