/* ik.c — the shortest-arc rotation and two-bone IK on any skeleton's limb. */
#include "kire/motion.h"

#include <math.h>
#include <string.h>

static void unit3(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n > 1e-12)
        for (int i = 0; i < 3; i++) v[i] /= n;
}

static double bone_len(const float *v) { return sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]); }

void kire_quat_arc(const double a[3], const double b[3], float q[4])
{
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    if (d < -0.999999) {
        double ax[3] = {0, -a[2], a[1]};
        if (fabs(a[0]) > 0.9 || (ax[1] * ax[1] + ax[2] * ax[2]) < 1e-6) {
            ax[0] = -a[1];
            ax[1] = a[0];
            ax[2] = 0;
        }
        double n = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
        q[0] = 0;
        q[1] = (float)(ax[0] / n);
        q[2] = (float)(ax[1] / n);
        q[3] = (float)(ax[2] / n);
        return;
    }
    q[0] = (float)(1 + d);
    q[1] = (float)c[0];
    q[2] = (float)c[1];
    q[3] = (float)c[2];
    kire_quat_normalize(q);
}

void kire_motion_two_bone_ik(kire_motion *out, const float *base_wr, const float *base_wp, int root, int mid, int end, int k,
                             const float *lr, const float *lm, const float *le, const float *foot_world, const double T[3],
                             const double hint[3])
{
    const int J = out->skel.n_joints;
    int pr = out->skel.parent[root];
    float qp[4] = {1, 0, 0, 0};
    if (pr >= 0) memcpy(qp, &base_wr[((size_t)k * J + pr) * 4], sizeof qp);
    const float *A = &base_wp[((size_t)k * J + root) * 3];
    const float *lp_mid = &out->local_pos[((size_t)k * J + mid) * 3], *lp_end = &out->local_pos[((size_t)k * J + end) * 3];
    double l1 = bone_len(lp_mid), l2 = bone_len(lp_end);
    float q_root[4], q_mid[4], q_end[4], tmp[4];
    kire_quat_mul(qp, lr, q_root);
    /* Elbow/knee position on the circle of solutions, nearest the hint. */
    double n[3] = {T[0] - A[0], T[1] - A[1], T[2] - A[2]};
    double d = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    double dmin = fabs(l1 - l2) * 1.0001 + 1e-9, dmax = (l1 + l2) * 0.999999;
    if (d < 1e-12) {
        float v[3];
        kire_quat_rotate(q_root, lp_mid, v);
        n[0] = v[0];
        n[1] = v[1];
        n[2] = v[2];
        d = dmin;
    }
    unit3(n);
    double dd = d < dmin ? dmin : (d > dmax ? dmax : d);
    double x = (l1 * l1 - l2 * l2 + dd * dd) / (2 * dd), h = sqrt(fmax(l1 * l1 - x * x, 0));
    double u[3] = {hint[0] - A[0], hint[1] - A[1], hint[2] - A[2]};
    double pu = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    for (int c = 0; c < 3; c++) u[c] -= pu * n[c];
    if (sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) < 1e-9) {
        float v[3];
        kire_quat_rotate(q_root, lp_mid, v);
        double pv = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        for (int c = 0; c < 3; c++) u[c] = v[c] - pv * n[c];
    }
    unit3(u);
    double E[3], Te[3];
    for (int c = 0; c < 3; c++) {
        E[c] = A[c] + n[c] * x + u[c] * h;
        Te[c] = A[c] + n[c] * dd;
    }
    /* Swing the upper bone onto A->E, the lower onto E->T. */
    float v1[3];
    kire_quat_rotate(q_root, lp_mid, v1);
    double a1[3] = {v1[0], v1[1], v1[2]}, b1[3] = {E[0] - A[0], E[1] - A[1], E[2] - A[2]};
    unit3(a1);
    unit3(b1);
    float sw[4];
    kire_quat_arc(a1, b1, sw);
    kire_quat_mul(sw, q_root, tmp);
    memcpy(q_root, tmp, sizeof tmp);
    kire_quat_mul(q_root, lm, q_mid);
    float v2[3];
    kire_quat_rotate(q_mid, lp_end, v2);
    double a2[3] = {v2[0], v2[1], v2[2]}, b2[3] = {Te[0] - E[0], Te[1] - E[1], Te[2] - E[2]};
    unit3(a2);
    unit3(b2);
    kire_quat_arc(a2, b2, sw);
    kire_quat_mul(sw, q_mid, tmp);
    memcpy(q_mid, tmp, sizeof tmp);
    if (foot_world) memcpy(q_end, foot_world, sizeof q_end);
    else kire_quat_mul(q_mid, le, q_end);
    /* Back to local rotations. */
    float inv[4];
    kire_quat_conj(qp, inv);
    kire_quat_mul(inv, q_root, &out->local_rot[((size_t)k * J + root) * 4]);
    kire_quat_conj(q_root, inv);
    kire_quat_mul(inv, q_mid, &out->local_rot[((size_t)k * J + mid) * 4]);
    kire_quat_conj(q_mid, inv);
    kire_quat_mul(inv, q_end, &out->local_rot[((size_t)k * J + end) * 4]);
    for (int j = 0; j < 3; j++) kire_quat_normalize(&out->local_rot[((size_t)k * J + (j == 0 ? root : j == 1 ? mid : end)) * 4]);
}

