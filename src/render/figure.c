/*
 * figure.c — the rendered person and room. The figure is ellipsoids around
 * the bones of a Kire skeleton pose, with what the pose model needs to see
 * a person facing the camera (../shared/docs/demo-figure.md): a face (eye
 * dots, nose, mouth), a shirt whose colour differs from the skin, trousers,
 * shoes, contrast with the room.
 */
#include "kire/landmarks.h"
#include "kire/motion.h"
#include "kire/render.h"

#include <math.h>
#include <string.h>

static const uint8_t SKIN[3] = {228, 180, 150}, SHIRT[3] = {40, 95, 205}, TROUSERS[3] = {55, 55, 68};
static const uint8_t SHOES[3] = {28, 26, 26}, EYES[3] = {15, 15, 20}, HAIR[3] = {55, 35, 22}, MOUTH[3] = {150, 50, 50};
static const uint8_t FLOOR_C[3] = {172, 158, 140}, WALL_C[3] = {214, 208, 196}, SKY[3] = {200, 196, 188};

#define NLAT 10
#define NLON 16

/* Ellipsoid: centre c, axes (columns of R) scaled by radii. */
static void ellipsoid(kire_raster *r, const double c[3], const double R[3][3], double ra, double rb, double rc,
                      const uint8_t rgb[3])
{
    float P[NLAT + 1][NLON][3], N[NLAT + 1][NLON][3];
    for (int i = 0; i <= NLAT; i++) {
        double th = M_PI * i / NLAT;
        for (int j = 0; j < NLON; j++) {
            double ph = 2 * M_PI * j / NLON;
            double u[3] = {sin(th) * cos(ph), cos(th), sin(th) * sin(ph)};
            double lp[3] = {u[0] * ra, u[1] * rb, u[2] * rc}, ln[3] = {u[0] / ra, u[1] / rb, u[2] / rc};
            for (int k = 0; k < 3; k++) {
                P[i][j][k] = (float)(c[k] + R[k][0] * lp[0] + R[k][1] * lp[1] + R[k][2] * lp[2]);
                N[i][j][k] = (float)(R[k][0] * ln[0] + R[k][1] * ln[1] + R[k][2] * ln[2]);
            }
        }
    }
    for (int i = 0; i < NLAT; i++)
        for (int j = 0; j < NLON; j++) {
            int j2 = (j + 1) % NLON;
            kire_raster_triangle(r, P[i][j], P[i + 1][j], P[i + 1][j2], N[i][j], N[i + 1][j], N[i + 1][j2], rgb);
            kire_raster_triangle(r, P[i][j], P[i + 1][j2], P[i][j2], N[i][j], N[i + 1][j2], N[i][j2], rgb);
        }
}

static void quat_mat(const float *q, double R[3][3]) { kire_quat_to_matrix(q, R); }

/* A limb between joint positions a and b, radius rad, oriented by joint rotation q. */
static void limb(kire_raster *r, const float *a, const float *b, const float *q, double rad, const uint8_t rgb[3])
{
    double y[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double L = sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
    if (L < 1e-6) return;
    for (int k = 0; k < 3; k++) y[k] /= L;
    double Q[3][3];
    quat_mat(q, Q);
    double x[3] = {Q[0][0], Q[1][0], Q[2][0]};
    double d = x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    for (int k = 0; k < 3; k++) x[k] -= d * y[k];
    double nx = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    if (nx < 1e-6) {
        x[0] = Q[0][2];
        x[1] = Q[1][2];
        x[2] = Q[2][2];
        d = x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
        for (int k = 0; k < 3; k++) x[k] -= d * y[k];
        nx = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    }
    for (int k = 0; k < 3; k++) x[k] /= nx;
    double z[3] = {x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]};
    double R[3][3] = {{x[0], y[0], z[0]}, {x[1], y[1], z[1]}, {x[2], y[2], z[2]}};
    double c[3] = {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
    ellipsoid(r, c, R, rad, L / 2 + rad * 0.35, rad, rgb);
}

/* An ellipsoid placed at joint position p + Q * off, axes along the joint's frame. */
static void part(kire_raster *r, const float *p, const float *q, double ox, double oy, double oz, double ra, double rb,
                 double rc, const uint8_t rgb[3])
{
    double Q[3][3];
    quat_mat(q, Q);
    double c[3];
    for (int k = 0; k < 3; k++) c[k] = p[k] + Q[k][0] * ox + Q[k][1] * oy + Q[k][2] * oz;
    ellipsoid(r, c, Q, ra, rb, rc, rgb);
}

static void room(kire_raster *r, int x0, int x1, int z0, int z1, float wall_z, float wall_w)
{
    kire_raster_clear(r, SKY);
    /* Floor Y = 0 in 1 m tiles (so the near-plane clip stays small) and a back wall. */
    for (int i = x0; i < x1; i++)
        for (int j = z0; j < z1; j++) {
            float a[3] = {(float)i, 0, (float)j}, b[3] = {(float)i + 1, 0, (float)j}, c[3] = {(float)i + 1, 0, (float)j + 1},
                  d[3] = {(float)i, 0, (float)j + 1};
            float n[3] = {0, 1, 0};
            uint8_t col[3];
            int chk = ((i + j) & 1) ? 8 : 0;
            for (int k = 0; k < 3; k++) col[k] = (uint8_t)(FLOOR_C[k] - chk);
            kire_raster_triangle(r, a, c, b, n, n, n, col);
            kire_raster_triangle(r, a, d, c, n, n, n, col);
        }
    float w[4][3] = {{-wall_w, 0, wall_z}, {wall_w, 0, wall_z}, {wall_w, 3.5f, wall_z}, {-wall_w, 3.5f, wall_z}};
    float n[3] = {0, 0, 1};
    kire_raster_triangle(r, w[0], w[1], w[2], n, n, n, WALL_C);
    kire_raster_triangle(r, w[0], w[2], w[3], n, n, n, WALL_C);
}

void kire_render_room(kire_raster *r) { room(r, -4, 4, -2, 5, -1.6f, 5); }

void kire_render_room_sized(kire_raster *r, double wall_z, double extent)
{
    int e = (int)ceil(extent);
    room(r, -e, e, (int)floor(wall_z), e, (float)wall_z, (float)(e + 1));
}

void kire_render_figure(kire_raster *r, const kire_motion *m, const float *wp, const float *wr, int k)
{
    const int J = m->skel.n_joints;
    if (J != KIRE_J_COUNT) return;
#define P(j) (&wp[((size_t)k * J + (j)) * 3])
#define Q(j) (&wr[((size_t)k * J + (j)) * 4])
    part(r, P(KIRE_J_HIPS), Q(KIRE_J_HIPS), 0, 0.03, 0, 0.155, 0.11, 0.105, TROUSERS);
    part(r, P(KIRE_J_SPINE), Q(KIRE_J_SPINE), 0, 0.08, 0, 0.14, 0.14, 0.095, SHIRT);
    part(r, P(KIRE_J_CHEST), Q(KIRE_J_CHEST), 0, 0.12, 0, 0.165, 0.17, 0.105, SHIRT);
    limb(r, P(KIRE_J_NECK), P(KIRE_J_HEAD), Q(KIRE_J_NECK), 0.045, SKIN);
    const float *h = P(KIRE_J_HEAD), *hq = Q(KIRE_J_HEAD);
    part(r, h, hq, 0, 0.09, 0.01, 0.085, 0.11, 0.10, SKIN);
    part(r, h, hq, 0, 0.13, -0.025, 0.09, 0.085, 0.09, HAIR);
    part(r, h, hq, 0.034, 0.105, 0.096, 0.014, 0.014, 0.01, EYES);
    part(r, h, hq, -0.034, 0.105, 0.096, 0.014, 0.014, 0.01, EYES);
    part(r, h, hq, 0, 0.075, 0.108, 0.014, 0.02, 0.016, SKIN);
    part(r, h, hq, 0, 0.04, 0.094, 0.026, 0.007, 0.01, MOUTH);
    for (int side = 0; side < 2; side++) {
        int arm = side ? KIRE_J_RARM : KIRE_J_LARM, fore = arm + 1, hand = arm + 2;
        double sx = side ? -1 : 1;
        limb(r, P(arm), P(fore), Q(arm), 0.052, SHIRT);
        limb(r, P(fore), P(hand), Q(fore), 0.04, SKIN);
        part(r, P(hand), Q(hand), sx * 0.055, 0, 0, 0.06, 0.024, 0.045, SKIN);
        int up = side ? KIRE_J_RUPLEG : KIRE_J_LUPLEG, leg = up + 1, foot = up + 2, toe = up + 3;
        limb(r, P(up), P(leg), Q(up), 0.075, TROUSERS);
        limb(r, P(leg), P(foot), Q(leg), 0.056, TROUSERS);
        /* Foot: ankle to toe tip (End Site of the toe joint). */
        float tip[3];
        float v[3];
        kire_quat_rotate(Q(toe), m->skel.end_offset[toe], v);
        for (int c = 0; c < 3; c++) tip[c] = P(toe)[c] + v[c];
        limb(r, P(foot), tip, Q(foot), 0.045, SHOES);
    }
#undef P
#undef Q
}
