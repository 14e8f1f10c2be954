/*
 * lift.c — the silhouette estimator's five tracked points lifted onto a
 * body: BlazePose's 33 points in the image and in metres, so that the
 * whole-clip solve, blocks, emphasis and BVH take them as they take
 * BlazePose's. The torso stands on the hips with the principal axis (or
 * the head) as up; arms and legs reach their tracked end points by
 * two-bone IK with the body's bone lengths, elbows bent down and out in
 * the image plane, knees bent toward the front.
 *
 * Working frame: metres from the hips, x to the image's right, y down,
 * z away from the camera (MediaPipe's world axes), all points at the
 * hips' depth except the bends and the face.
 */
#include "kire/silhouette.h"
#include "kire/vec3.h"

#include <string.h>

/* a's direction, or fallback when a has none. */
static v3 unit_or(v3 a, v3 fallback) { return len(a) > 1e-9 ? unit(a) : fallback; }

static void put(kire_pose_result *r, const kire_sil_body *b, double s, int k, v3 p, double vis)
{
    r->world[k][0] = (float)p.x, r->world[k][1] = (float)p.y, r->world[k][2] = (float)p.z;
    r->image[k][0] = (float)(b->hx + p.x * s);
    r->image[k][1] = (float)(b->hy + p.y * s);
    r->image[k][2] = (float)(p.z * s);
    r->image[k][3] = (float)vis;
    r->image[k][4] = 0.99f;
}

/* The face around the ears' midpoint (metres, body scale k): nose and mouth in front, eyes above. */
static void lift_face(kire_pose_result *r, const kire_sil_body *b, double s, double k, v3 ears, v3 t, v3 left, v3 front,
                      double vf)
{
    v3 eye = add(ears, add(mul(t, 0.03 * k), mul(front, 0.08 * k)));
    put(r, b, s, KIRE_LM_NOSE, add(ears, add(mul(t, -0.01 * k), mul(front, 0.10 * k))), vf);
    static const double eye_x[3] = {0.02, 0.035, 0.05};
    for (int e = 0; e < 3; e++) {
        put(r, b, s, KIRE_LM_LEFT_EYE_INNER + e, add(eye, mul(left, eye_x[e] * k)), vf);
        put(r, b, s, KIRE_LM_RIGHT_EYE_INNER + e, add(eye, mul(left, -eye_x[e] * k)), vf);
    }
    put(r, b, s, KIRE_LM_LEFT_EAR, add(ears, mul(left, 0.075 * k)), vf);
    put(r, b, s, KIRE_LM_RIGHT_EAR, add(ears, mul(left, -0.075 * k)), vf);
    v3 mouth = add(ears, add(mul(t, -0.04 * k), mul(front, 0.085 * k)));
    put(r, b, s, KIRE_LM_MOUTH_LEFT, add(mouth, mul(left, 0.025 * k)), vf);
    put(r, b, s, KIRE_LM_MOUTH_RIGHT, add(mouth, mul(left, -0.025 * k)), vf);
}

void kire_sil_lift(const kire_sil_body *b, double facing, const float point[KIRE_SIL_POINTS][2],
                   const int found[KIRE_SIL_POINTS], double height_m, kire_pose_result *r)
{
    kire_body d;
    kire_body_default(&d);
    const double k = height_m / 1.70, s = b->height_px / height_m; /* body scale; pixels per metre */
    v3 up = {b->ux, b->uy, 0}, left = {b->rx * facing, b->ry * facing, 0}, front = {0, 0, -facing};
    v3 P[KIRE_SIL_POINTS];
    for (int i = 0; i < KIRE_SIL_POINTS; i++) P[i] = (v3){(point[i][0] - b->hx) / s, (point[i][1] - b->hy) / s, 0};
    double vis[KIRE_SIL_POINTS];
    for (int i = 0; i < KIRE_SIL_POINTS; i++) vis[i] = found[i] ? 0.9 : 0.3;
    memset(r, 0, sizeof *r);
    r->present = 1;
    r->score = 1;

    /* Torso and face: up the line from the hips to the head. */
    v3 t = unit_or(P[KIRE_SIL_HEAD], up);
    if (dot(t, up) < 0.5) t = up;
    v3 sc = mul(t, d.torso * k), ears = add(sc, mul(t, d.neck_head * k));
    v3 sh[2] = {add(sc, mul(left, d.shoulder_half * k)), sub(sc, mul(left, d.shoulder_half * k))};
    v3 hip[2] = {mul(left, d.hip_half * k), mul(left, -d.hip_half * k)};
    const double vt = 0.9;
    put(r, b, s, KIRE_LM_LEFT_SHOULDER, sh[0], vt);
    put(r, b, s, KIRE_LM_RIGHT_SHOULDER, sh[1], vt);
    put(r, b, s, KIRE_LM_LEFT_HIP, hip[0], vt);
    put(r, b, s, KIRE_LM_RIGHT_HIP, hip[1], vt);
    lift_face(r, b, s, k, ears, t, left, front, vis[KIRE_SIL_HEAD]);

    for (int side = 0; side < 2; side++) {
        v3 out = side ? mul(left, -1) : left;
        /* Arm: the tracked point is the hand's tip; the wrist a hand's length back toward the shoulder. */
        int hk = side ? KIRE_SIL_RIGHT_HAND : KIRE_SIL_LEFT_HAND;
        v3 hd = unit_or(sub(P[hk], sh[side]), mul(t, -1)), w, wrist_target = sub(P[hk], mul(hd, d.hand * k));
        /* The elbow bends down and out: the hint a step that way from the shoulder. */
        v3 elbow = kire_v3_two_bone(sh[side], wrist_target, add(sh[side], add(mul(t, -1), mul(out, 0.5))), d.upper_arm * k,
                                    d.forearm * k, front, &w);
        hd = unit_or(sub(P[hk], w), unit_or(sub(w, elbow), hd)); /* the hand points at the tip seen */
        double va = vis[hk], ve = 0.7 * va;
        put(r, b, s, side ? KIRE_LM_RIGHT_ELBOW : KIRE_LM_LEFT_ELBOW, elbow, ve);
        put(r, b, s, side ? KIRE_LM_RIGHT_WRIST : KIRE_LM_LEFT_WRIST, w, va);
        put(r, b, s, side ? KIRE_LM_RIGHT_INDEX : KIRE_LM_LEFT_INDEX, add(w, add(mul(hd, d.hand * k), mul(front, 0.015 * k))), va);
        put(r, b, s, side ? KIRE_LM_RIGHT_PINKY : KIRE_LM_LEFT_PINKY, add(w, add(mul(hd, 0.85 * d.hand * k), mul(front, -0.025 * k))), va);
        put(r, b, s, side ? KIRE_LM_RIGHT_THUMB : KIRE_LM_LEFT_THUMB, add(w, add(mul(hd, 0.45 * d.hand * k), mul(front, 0.035 * k))), va);
        /* Leg: the tracked point is the bottom of the foot; the ankle an ankle height above it. */
        int fk = side ? KIRE_SIL_RIGHT_FOOT : KIRE_SIL_LEFT_FOOT;
        v3 a, ankle_target = add(P[fk], mul(up, d.ankle_height * k));
        v3 knee = kire_v3_two_bone(hip[side], ankle_target, add(hip[side], front), d.thigh * k, d.shin * k, mul(left, -1), &a);
        double vl = vis[fk];
        put(r, b, s, side ? KIRE_LM_RIGHT_KNEE : KIRE_LM_LEFT_KNEE, knee, 0.7 * vl);
        put(r, b, s, side ? KIRE_LM_RIGHT_ANKLE : KIRE_LM_LEFT_ANKLE, a, vl);
        v3 sole = sub(a, mul(up, d.ankle_height * k));
        put(r, b, s, side ? KIRE_LM_RIGHT_HEEL : KIRE_LM_LEFT_HEEL, add(sole, add(mul(up, 0.015 * k), mul(front, -0.05 * k))), vl);
        put(r, b, s, side ? KIRE_LM_RIGHT_FOOT_INDEX : KIRE_LM_LEFT_FOOT_INDEX, add(sole, mul(front, 0.75 * d.foot * k)), vl);
    }
    /* The crop the points came from: the body's box. */
    r->roi = (kire_rect){(float)(b->hx + 0.05 * b->height_px * b->ux), (float)(b->hy + 0.05 * b->height_px * b->uy),
                         (float)(1.2 * b->height_px), (float)(1.2 * b->height_px), 0};
}
