/* quat.c — quaternions (w, x, y, z) and Euler-angle conversion in any axis order. */
#include "kire/motion.h"

#include <math.h>
#include <string.h>

void kire_quat_identity(float q[4])
{
    q[0] = 1;
    q[1] = q[2] = q[3] = 0;
}

void kire_quat_mul(const float a[4], const float b[4], float o[4])
{
    float w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    float x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    float y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    float z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    o[0] = w;
    o[1] = x;
    o[2] = y;
    o[3] = z;
}

void kire_quat_conj(const float q[4], float o[4])
{
    o[0] = q[0];
    o[1] = -q[1];
    o[2] = -q[2];
    o[3] = -q[3];
}

void kire_quat_rotate(const float q[4], const float v[3], float o[3])
{
    /* v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z). */
    float ux = q[1], uy = q[2], uz = q[3], w = q[0];
    float tx = 2 * (uy * v[2] - uz * v[1]), ty = 2 * (uz * v[0] - ux * v[2]), tz = 2 * (ux * v[1] - uy * v[0]);
    float x = v[0] + w * tx + (uy * tz - uz * ty);
    float y = v[1] + w * ty + (uz * tx - ux * tz);
    float z = v[2] + w * tz + (ux * ty - uy * tx);
    o[0] = x;
    o[1] = y;
    o[2] = z;
}

void kire_quat_normalize(float q[4])
{
    double n = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3]);
    if (n < 1e-12) {
        kire_quat_identity(q);
        return;
    }
    for (int i = 0; i < 4; i++) q[i] = (float)(q[i] / n);
}

void kire_quat_from_axis_angle(const float axis[3], float angle, float o[4])
{
    double n = sqrt((double)axis[0] * axis[0] + (double)axis[1] * axis[1] + (double)axis[2] * axis[2]);
    if (n < 1e-12) {
        kire_quat_identity(o);
        return;
    }
    double s = sin(angle * 0.5) / n;
    o[0] = (float)cos(angle * 0.5);
    o[1] = (float)(axis[0] * s);
    o[2] = (float)(axis[1] * s);
    o[3] = (float)(axis[2] * s);
}

void kire_quat_to_matrix(const float q[4], double R[3][3])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0][0] = 1 - 2 * (y * y + z * z);
    R[0][1] = 2 * (x * y - w * z);
    R[0][2] = 2 * (x * z + w * y);
    R[1][0] = 2 * (x * y + w * z);
    R[1][1] = 1 - 2 * (x * x + z * z);
    R[1][2] = 2 * (y * z - w * x);
    R[2][0] = 2 * (x * z - w * y);
    R[2][1] = 2 * (y * z + w * x);
    R[2][2] = 1 - 2 * (x * x + y * y);
}

void kire_quat_from_matrix(const double R[3][3], float o[4])
{
    double tr = R[0][0] + R[1][1] + R[2][2], w, x, y, z;
    if (tr > 0) {
        double s = sqrt(tr + 1.0) * 2;
        w = 0.25 * s;
        x = (R[2][1] - R[1][2]) / s;
        y = (R[0][2] - R[2][0]) / s;
        z = (R[1][0] - R[0][1]) / s;
    } else if (R[0][0] > R[1][1] && R[0][0] > R[2][2]) {
        double s = sqrt(1.0 + R[0][0] - R[1][1] - R[2][2]) * 2;
        w = (R[2][1] - R[1][2]) / s;
        x = 0.25 * s;
        y = (R[0][1] + R[1][0]) / s;
        z = (R[0][2] + R[2][0]) / s;
    } else if (R[1][1] > R[2][2]) {
        double s = sqrt(1.0 + R[1][1] - R[0][0] - R[2][2]) * 2;
        w = (R[0][2] - R[2][0]) / s;
        x = (R[0][1] + R[1][0]) / s;
        y = 0.25 * s;
        z = (R[1][2] + R[2][1]) / s;
    } else {
        double s = sqrt(1.0 + R[2][2] - R[0][0] - R[1][1]) * 2;
        w = (R[1][0] - R[0][1]) / s;
        x = (R[0][2] + R[2][0]) / s;
        y = (R[1][2] + R[2][1]) / s;
        z = 0.25 * s;
    }
    if (w < 0) {
        w = -w;
        x = -x;
        y = -y;
        z = -z;
    }
    o[0] = (float)w;
    o[1] = (float)x;
    o[2] = (float)y;
    o[3] = (float)z;
    kire_quat_normalize(o);
}

void kire_quat_slerp(const float a[4], const float b[4], float t, float o[4])
{
    double d = (double)a[0] * b[0] + (double)a[1] * b[1] + (double)a[2] * b[2] + (double)a[3] * b[3];
    float bb[4] = {b[0], b[1], b[2], b[3]};
    if (d < 0) {
        d = -d;
        for (int i = 0; i < 4; i++) bb[i] = -bb[i];
    }
    double wa, wb;
    if (d > 0.9995) {
        wa = 1 - t;
        wb = t;
    } else {
        double th = acos(d), s = sin(th);
        wa = sin((1 - t) * th) / s;
        wb = sin(t * th) / s;
    }
    for (int i = 0; i < 4; i++) o[i] = (float)(wa * a[i] + wb * bb[i]);
    kire_quat_normalize(o);
}

void kire_quat_from_euler(const int *axes, const double *angles, int n, float out[4])
{
    kire_quat_identity(out);
    for (int i = 0; i < n; i++) {
        float ax[3] = {0, 0, 0}, q[4], r[4];
        ax[axes[i]] = 1;
        kire_quat_from_axis_angle(ax, (float)angles[i], q);
        kire_quat_mul(out, q, r);
        memcpy(out, r, sizeof r);
    }
    kire_quat_normalize(out);
}

static double wrap_near(double a, double ref)
{
    return a - 2 * M_PI * floor((a - ref) / (2 * M_PI) + 0.5);
}

void kire_quat_to_euler(const float q[4], const int axes[3], const double *prev, double out[3])
{
    double R[3][3];
    kire_quat_to_matrix(q, R);
    int i = axes[0], j = axes[1], k = axes[2];
    /* Parity: +1 when (i, j, k) is a cyclic order of (X, Y, Z). */
    double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
    double sb = s * R[i][k];
    sb = sb > 1 ? 1 : (sb < -1 ? -1 : sb);
    /* atan2 rather than asin: well conditioned near +-90 degrees. */
    double a, b = atan2(s * R[i][k], hypot(R[i][i], R[i][j])), c;
    if (fabs(sb) < 0.9999999) {
        a = atan2(-s * R[j][k], R[k][k]);
        c = atan2(-s * R[i][j], R[i][i]);
    } else {
        /* Gimbal lock: put the whole turn on the first axis. */
        c = 0;
        float qj[4], qjc[4], m[4];
        double ang[1] = {b};
        int ax[1] = {j};
        kire_quat_from_euler(ax, ang, 1, qj);
        kire_quat_conj(qj, qjc);
        kire_quat_mul(q, qjc, m);
        double M[3][3];
        kire_quat_to_matrix(m, M);
        int p = (i + 1) % 3, r = (i + 2) % 3;
        a = atan2(M[r][p], M[p][p]);
    }
    double cand[2][3] = {{a, b, c}, {a + M_PI, M_PI - b, c + M_PI}};
    if (!prev) {
        for (int t = 0; t < 3; t++) out[t] = wrap_near(cand[0][t], 0);
        return;
    }
    double best = INFINITY;
    for (int n = 0; n < 2; n++) {
        double e[3], dist = 0;
        for (int t = 0; t < 3; t++) {
            e[t] = wrap_near(cand[n][t], prev[t]);
            dist += (e[t] - prev[t]) * (e[t] - prev[t]);
        }
        if (dist < best) {
            best = dist;
            memcpy(out, e, sizeof e);
        }
    }
}
