/*
 * frame.c — one frame of Kire's skeleton from 33 target points (BlazePose's
 * landmark set, world axes X right, Y up, Z toward the camera, metres):
 * the trunk and head aimed from the hip, shoulder, ear and nose targets;
 * arms and legs by two-bone IK onto the wrist and ankle targets (bone
 * lengths exact, elbow and knee toward their own targets, knees never
 * bending backwards, no snap at full reach), or aimed through given elbows
 * and knees (kire_frame_solver.middle: the whole-clip solve's smoothed
 * ones); hands from index and pinky, feet from the toes.
 */
#include "fit_internal.h"

#include <string.h>

/* The bend's side, as a share of the limb's length: the last frame's side
 * counts as an offset of the hint from the root-end line this large, so a
 * hint near the line (a target limb nearly straight, BlazePose's tremble
 * about it) turns the bend no faster than its offset grows. */
#define BEND_SIDE_SOFT 0.2
/* Soft reach, as a share of the limb's length: within this of full reach
 * the end's distance eases toward full reach (exponentially) instead of
 * stopping there, so a limb straightening and bending near full reach does
 * not snap (a knee popping forward and back at every step); a limb held
 * straight keeps a slight bend (at full reach a knee 3.5 cm off the line,
 * some 10 degrees), as people stand. */
#define REACH_SOFT 0.01

const int kire_fit_parent[KIRE_J_COUNT] = {-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19};
const int kire_fit_middle_joint[KIRE_FIT_MIDDLE] = {KIRE_J_LFOREARM, KIRE_J_RFOREARM, KIRE_J_LLEG, KIRE_J_RLEG};

m3 kire_fit_align(v3 d0, v3 s0, v3 d, v3 s)
{
    v3 a1 = unit(d0), b1 = unit(d);
    if (len(b1) == 0) b1 = a1;
    v3 a2 = unit(sub(s0, mul(a1, dot(s0, a1))));
    v3 b2 = unit(sub(s, mul(b1, dot(s, b1))));
    if (len(b2) == 0) { /* secondary parallel to primary: any perpendicular */
        v3 t = fabs(b1.x) < 0.9 ? V(1, 0, 0) : V(0, 1, 0);
        b2 = unit(sub(t, mul(b1, dot(t, b1))));
    }
    v3 a3 = cross(a1, a2), b3 = cross(b1, b2);
    m3 R;
    double A[3][3] = {{a1.x, a2.x, a3.x}, {a1.y, a2.y, a3.y}, {a1.z, a2.z, a3.z}};
    double B[3][3] = {{b1.x, b2.x, b3.x}, {b1.y, b2.y, b3.y}, {b1.z, b2.z, b3.z}};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) R.m[r][c] = B[r][0] * A[c][0] + B[r][1] * A[c][1] + B[r][2] * A[c][2];
    return R;
}

/* BlazePose's hip points lie on the body's outline, outside and below the centres of the hip
 * joints (the femoral heads) about which a skeleton's thighs turn: against the truth's hip joints,
 * in each frame's trunk axes after the similarity that PA-MPJPE aligns with, BlazePose's hips stood
 * wider on all 17 ground-truth clips (Kire's figure, the Bandai-Namco and CMU mocap, the MMD dance,
 * the Mixamo characters: the truth's width 0.57-0.92 of BlazePose's, relative to the thighs'
 * lengths) and lower on 15 (by 10-77 mm). On BlazePose's hips a skeleton's thighs splay out, and a
 * character given its rotations stands with its legs apart. Over the 17 clips (means, whole-clip solve;
 * README step 8), from 78.30 mm PA-MPJPE with BlazePose's hips: the width at 0.6 / 0.7 of
 * BlazePose's, not raised, 77.34 / 77.22; raised 0.06 of the trunk (about 3 cm for an adult), the
 * width at 1 / 0.8 / 0.7 / 0.6, 76.66 / 75.66 / 75.48 / 75.51; at 0.7, raised 0.03 / 0.06 / 0.08 /
 * 0.1, 76.17 / 75.48 / 75.37 / 75.54 (acceleration error 8.22 -> 8.12 mm/frame^2 and jitter 4.13 ->
 * 4.01 mm/frame^3 at the chosen 0.7 and 0.06). */
void kire_fit_hip_joints(v3 *T)
{
    v3 l = T[KIRE_LM_LEFT_HIP], r = T[KIRE_LM_RIGHT_HIP], h = mid(l, r);
    v3 up = sub(mid(T[KIRE_LM_LEFT_SHOULDER], T[KIRE_LM_RIGHT_SHOULDER]), h);
    v3 c = add(h, mul(up, KIRE_HIP_JOINT_RAISE)), half = mul(sub(l, r), 0.5 * KIRE_HIP_JOINT_WIDTH);
    T[KIRE_LM_LEFT_HIP] = add(c, half);
    T[KIRE_LM_RIGHT_HIP] = sub(c, half);
}

void kire_fit_hip_points(const float *wp, float out[2][3])
{
    const float *l = &wp[KIRE_J_LUPLEG * 3], *r = &wp[KIRE_J_RUPLEG * 3], *s = &wp[KIRE_J_NECK * 3];
    for (int c = 0; c < 3; c++) { /* the neck stands at the shoulders' midpoint, the trunk's far end */
        double centre = 0.5 * (l[c] + r[c]), h = (centre - KIRE_HIP_JOINT_RAISE * s[c]) / (1 - KIRE_HIP_JOINT_RAISE);
        double half = 0.5 * (l[c] - r[c]) / KIRE_HIP_JOINT_WIDTH;
        out[0][c] = (float)(h + half);
        out[1][c] = (float)(h - half);
    }
}

/* Bend-plane normal of a limb, blended toward a fallback when the limb is straight. */
static v3 bend_normal(v3 a, v3 b, v3 fallback)
{
    v3 n = cross(a, b);
    double sn = len(n) / fmax(len(a) * len(b), 1e-12);
    double w = (sn - 0.12) / 0.2;
    w = w < 0 ? 0 : (w > 1 ? 1 : w);
    v3 r = add(mul(unit(n), w), mul(unit(fallback), 1 - w));
    return len(r) > 1e-9 ? unit(r) : unit(fallback);
}

void kire_fit_store_frame(kire_motion *m, int k, const m3 *W, v3 root)
{
    const int J = KIRE_J_COUNT;
    for (int j = 0; j < J; j++) {
        int p = kire_fit_parent[j];
        m3 L;
        if (p < 0) L = W[j];
        else {
            m3 Pt = mt(&W[p]);
            L = mm(&Pt, &W[j]);
        }
        kire_quat_from_matrix(L.m, &m->local_rot[((size_t)k * J + j) * 4]);
    }
    float *r = &m->local_pos[(size_t)k * J * 3];
    r[0] = (float)root.x;
    r[1] = (float)root.y;
    r[2] = (float)root.z;
}

/* Half of the hand's twist about the forearm's axis (bone-local `axis`) is
 * taken by the forearm, as the radius turns about the ulna: no
 * candy-wrapper wrists. The hand's world rotation and every position stay. */
static void spread_twist(m3 *fore, const m3 *hand, v3 axis)
{
    m3 Ft = mt(fore), L = mm(&Ft, hand);
    float q[4];
    kire_quat_from_matrix(L.m, q);
    double along = q[1] * axis.x + q[2] * axis.y + q[3] * axis.z;
    double angle = 2 * atan2(along, q[0]);
    if (angle > M_PI) angle -= 2 * M_PI;
    if (angle < -M_PI) angle += 2 * M_PI;
    float a[3] = {(float)axis.x, (float)axis.y, (float)axis.z}, r[4];
    kire_quat_from_axis_angle(a, (float)(0.5 * angle), r);
    double R[3][3];
    kire_quat_to_matrix(r, R);
    m3 Rm;
    memcpy(Rm.m, R, sizeof R);
    *fore = mm(fore, &Rm);
}

/* Two-bone IK from root A (bone lengths l1, l2) toward end target E, the
 * middle joint on the side of hint M, softened toward the side the bend
 * normal `normal` gives (the last frame's) by side_soft, the reach eased
 * within reach_soft of full (both shares of l1 + l2). Returns the middle
 * joint; *end gets the reached end. */
static v3 two_bone(v3 A, v3 E, v3 M, double l1, double l2, v3 normal, double side_soft, double reach_soft, v3 *end)
{
    v3 d = sub(E, A);
    double dl = len(d), full = (l1 + l2) * 0.9999, lo = fabs(l1 - l2) + 1e-4, ds = reach_soft * (l1 + l2);
    v3 u = dl > 1e-9 ? mul(d, 1.0 / dl) : unit(sub(M, A));
    if (ds > 0 && dl > full - ds) dl = full - ds * exp(-(dl - (full - ds)) / ds);
    if (dl > full) dl = full;
    if (dl < lo) dl = lo;
    *end = add(A, mul(u, dl));
    v3 h = sub(M, A), last = unit(cross(u, normal)); /* the last frame's side of the middle joint */
    v3 perp = add(sub(h, mul(u, dot(h, u))), mul(last, side_soft * (l1 + l2)));
    if (len(perp) < 1e-9) perp = cross(u, fabs(u.x) < 0.9 ? V(1, 0, 0) : V(0, 1, 0));
    perp = unit(perp);
    double a = (l1 * l1 - l2 * l2 + dl * dl) / (2 * dl), hh = sqrt(fmax(0, l1 * l1 - a * a));
    return add(A, add(mul(u, a), mul(perp, hh)));
}

/* The limb from root A aimed through middle joint M (bone lengths l1, l2) at end target E: the
 * middle joint l1 from A toward M, the end l2 from it toward E (missing E by as much as M is off
 * the circle two-bone IK would put it on). Returns the middle joint; *end gets the end. */
static v3 aim_through(v3 A, v3 M, v3 E, double l1, double l2, v3 *end)
{
    v3 m = add(A, mul(unit(sub(M, A)), l1));
    *end = add(m, mul(unit(sub(E, m)), l2));
    return m;
}

/* The middle joint aimed through M, at most MIDDLE_OFF_M from where two-bone IK puts it (exact). */
#define MIDDLE_OFF_M 0.05
static v3 aim_near(v3 A, v3 M, v3 exact, v3 E, double l1, double l2, v3 *end)
{
    v3 m = add(A, mul(unit(sub(M, A)), l1)), d = sub(m, exact);
    double off = len(d);
    if (off > MIDDLE_OFF_M) m = add(exact, mul(d, MIDDLE_OFF_M / off));
    return aim_through(A, m, E, l1, l2, end);
}

/* An arm's reach (shoulder joint to wrist) is taken ARM_BEND_SHARE of the
 * way from the wrist target's distance to the reach at which the elbow
 * bends as the targets' own does (their shoulder-wrist distance over their
 * two bones' lengths): BlazePose's arm is a few per cent shorter or longer
 * than the skeleton's from frame to frame, near full reach a per cent of
 * reach is some ten degrees of bend, and two-bone IK onto the wrist alone
 * bent straight arms (the mocap walk at 35 degrees: a left elbow bent 54
 * degrees on average against the truth's 19 and BlazePose's 21). Over the
 * 17 ground-truth clips (means), at 0 (the wrist's distance: until
 * 2026-12-25) / 0.25 / 0.5 / 0.75 / 1: PA-MPJPE 78.47 / 78.37 / 78.30 /
 * 78.22 / 78.40 mm, acceleration error 8.26 / 8.21 / 8.22 / 8.22 / 8.26
 * mm/frame^2, Kire's figure's hand peak 0.86 / 0.87 / 0.87 / 0.88 / 0.88
 * of the truth's; the real clips' reprojection within 0.1 px. Where the
 * whole way, the wrist misses its target by all of BlazePose's error in
 * the arm's length. */
#define ARM_BEND_SHARE 0.5

/* The wrist target wr moved along the line from the shoulder joint A to it, to the reach
 * ARM_BEND_SHARE gives (t_sh, t_el: the shoulder's and elbow's targets; l1, l2: the bones). */
static v3 reach_with_bend(v3 A, v3 t_sh, v3 t_el, v3 wr, double l1, double l2)
{
    double bones = len(sub(t_el, t_sh)) + len(sub(wr, t_el)), dl = len(sub(wr, A));
    if (bones < 1e-6 || dl < 1e-6) return wr;
    double bent = len(sub(wr, t_sh)) / bones * (l1 + l2), want = dl + ARM_BEND_SHARE * (bent - dl);
    return add(A, mul(sub(wr, A), want / dl));
}

static void solve_arms(const v3 *T, const kire_skeleton *s, kire_frame_solver *st, m3 *W, v3 *P)
{
#define OFF(j) V(s->offset[j][0], s->offset[j][1], s->offset[j][2])
#define CHILD(j, c) (P[c] = add(P[j], mv(&W[j], OFF(c))))
    v3 chest_fwd = mv(&W[KIRE_J_CHEST], V(0, 0, 1));
    for (int side = 0; side < 2; side++) {
        int sh = side ? KIRE_J_RSHOULDER : KIRE_J_LSHOULDER, arm = sh + 1, fore = sh + 2, hand = sh + 3;
        double sx = side ? -1 : 1;
        v3 t_sh = T[side ? KIRE_LM_RIGHT_SHOULDER : KIRE_LM_LEFT_SHOULDER], t_el = T[side ? KIRE_LM_RIGHT_ELBOW : KIRE_LM_LEFT_ELBOW], t_wr = T[side ? KIRE_LM_RIGHT_WRIST : KIRE_LM_LEFT_WRIST];
        v3 t_ix = T[side ? KIRE_LM_RIGHT_INDEX : KIRE_LM_LEFT_INDEX], t_pk = T[side ? KIRE_LM_RIGHT_PINKY : KIRE_LM_LEFT_PINKY];
        CHILD(KIRE_J_CHEST, sh);
        W[sh] = kire_fit_align(V(sx, 0, 0), V(0, 0, 1), sub(t_sh, P[sh]), chest_fwd);
        CHILD(sh, arm);
        v3 n0 = V(0, -sx, 0); /* elbow hinge axis at rest */
        v3 fb = st->have_prev ? st->prev_ref[arm] : mv(&W[sh], n0);
        v3 el = t_el, wr = t_wr, reach = t_wr;
        double l1 = fabs(OFF(fore).x), l2 = fabs(OFF(hand).x);
        if (st->ik) {
            reach = reach_with_bend(P[arm], t_sh, t_el, t_wr, l1, l2);
            el = two_bone(P[arm], reach, st->middle ? st->middle[side] : t_el, l1, l2, fb, st->have_prev ? BEND_SIDE_SOFT : 0, REACH_SOFT, &wr);
            if (st->middle) el = aim_near(P[arm], st->middle[side], el, reach, l1, l2, &wr);
        }
        v3 n = bend_normal(sub(el, P[arm]), sub(wr, el), fb);
        st->prev_ref[arm] = n;
        W[arm] = kire_fit_align(V(sx, 0, 0), n0, sub(el, P[arm]), n);
        CHILD(arm, fore);
        W[fore] = kire_fit_align(V(sx, 0, 0), n0, sub(wr, P[fore]), n);
        CHILD(fore, hand);
        /* Aimed through a middle joint, the wrist can miss its target by millimetres: the hand keeps
         * its direction from the wrist target (as tracked, not moved to the reach), or it would
         * tremble about its wrist by as much. */
        v3 from = st->ik && st->middle ? t_wr : P[hand];
        W[hand] = kire_fit_align(V(sx, 0, 0), V(0, 0, 1), sub(mid(t_ix, t_pk), from), sub(t_ix, t_pk));
        spread_twist(&W[fore], &W[hand], V(sx, 0, 0));
    }
}

/* The foot's aim (ankle P toward the toe target) tipped up where the toe
 * tip, reach metres along it, would sink under the floor: the tip stays
 * KIRE_HEEL_ABOVE_SOLE over Y = 0 (at most a level foot); the heading is
 * kept, or taken from fwd where the aim is straight down. A skeleton's
 * foot is longer than a foreshortened landmark foot, and aimed down at the
 * same angle its toes went into the floor. */
static v3 toe_over_floor(v3 aim, v3 P, double reach, v3 fwd)
{
    v3 d = unit(aim);
    double ymin = fmin((KIRE_HEEL_ABOVE_SOLE - P.y) / reach, 0);
    if (d.y >= ymin) return aim;
    v3 h = V(d.x, 0, d.z);
    if (dot(h, h) < 1e-8) h = V(fwd.x, 0, fwd.z);
    if (dot(h, h) < 1e-8) return aim;
    return add(mul(unit(h), sqrt(1 - ymin * ymin)), V(0, ymin, 0));
}

static void solve_legs(const v3 *T, const kire_skeleton *s, kire_frame_solver *st, m3 *W, v3 *P)
{
    v3 lateral = mv(&W[KIRE_J_HIPS], V(1, 0, 0));
    for (int side = 0; side < 2; side++) {
        int up = side ? KIRE_J_RUPLEG : KIRE_J_LUPLEG, leg = up + 1, foot = up + 2, toe = up + 3;
        v3 t_kn = T[side ? KIRE_LM_RIGHT_KNEE : KIRE_LM_LEFT_KNEE];
        v3 t_an = T[side ? KIRE_LM_RIGHT_ANKLE : KIRE_LM_LEFT_ANKLE], t_toe = T[side ? KIRE_LM_RIGHT_FOOT_INDEX : KIRE_LM_LEFT_FOOT_INDEX];
        CHILD(KIRE_J_HIPS, up);
        v3 fb = st->have_prev ? st->prev_ref[up] : lateral;
        v3 kn = t_kn, an = t_an;
        if (st->ik) {
            /* Knees never bend backwards: the hint is kept in front of the hip-ankle line (reflected),
             * a middle joint aimed through no further back than on it (moved onto it, continuously). */
            v3 u = unit(sub(t_an, P[up])), fwd = unit(cross(u, lateral));
            double l1 = fabs(OFF(leg).y), l2 = fabs(OFF(foot).y);
            v3 m = st->middle ? st->middle[2 + side] : t_kn;
            double bk = dot(sub(m, P[up]), fwd);
            kn = two_bone(P[up], t_an, bk < 0 ? sub(m, mul(fwd, 2 * bk)) : m, l1, l2, fb, st->have_prev ? BEND_SIDE_SOFT : 0, REACH_SOFT, &an);
            if (st->middle) kn = aim_near(P[up], bk < 0 ? sub(m, mul(fwd, bk)) : m, kn, t_an, l1, l2, &an);
        }
        v3 n = bend_normal(sub(kn, P[up]), sub(an, kn), fb);
        if (st->ik && dot(n, lateral) < 0) n = mul(n, -1);
        st->prev_ref[up] = n;
        W[up] = kire_fit_align(V(0, -1, 0), V(1, 0, 0), sub(kn, P[up]), n);
        CHILD(up, leg);
        W[leg] = kire_fit_align(V(0, -1, 0), V(1, 0, 0), sub(an, P[leg]), n);
        CHILD(leg, foot);
        v3 aim = sub(t_toe, P[foot]);
        if (st->floor) {
            const float *e = s->end_offset[toe];
            double reach = len(OFF(toe)) + len(V(e[0], e[1], e[2])); /* both along the foot */
            aim = toe_over_floor(aim, P[foot], reach, mv(&W[leg], V(0, 0, 1)));
        }
        W[foot] = kire_fit_align(kire_foot_dir0(), V(1, 0, 0), aim, mv(&W[leg], V(1, 0, 0)));
        CHILD(foot, toe);
        W[toe] = W[foot];
    }
}

void kire_fit_solve_frame(const v3 *T, const kire_skeleton *s, kire_frame_solver *st, m3 *W, v3 *P)
{
    v3 lhip = T[KIRE_LM_LEFT_HIP], rhip = T[KIRE_LM_RIGHT_HIP], H = mid(lhip, rhip);
    v3 lsh = T[KIRE_LM_LEFT_SHOULDER], rsh = T[KIRE_LM_RIGHT_SHOULDER], S = mid(lsh, rsh);
    v3 lear = T[KIRE_LM_LEFT_EAR], rear = T[KIRE_LM_RIGHT_EAR], HC = mid(lear, rear), nose = T[KIRE_LM_NOSE];
    P[KIRE_J_HIPS] = H;
    W[KIRE_J_HIPS] = kire_fit_align(V(1, 0, 0), V(0, 1, 0), sub(lhip, rhip), sub(S, H));
    CHILD(KIRE_J_HIPS, KIRE_J_SPINE);
    v3 lateral = add(unit(sub(lhip, rhip)), unit(sub(lsh, rsh)));
    W[KIRE_J_SPINE] = kire_fit_align(V(0, 1, 0), V(1, 0, 0), sub(S, P[KIRE_J_SPINE]), lateral);
    CHILD(KIRE_J_SPINE, KIRE_J_CHEST);
    W[KIRE_J_CHEST] = kire_fit_align(V(0, 1, 0), V(1, 0, 0), sub(S, P[KIRE_J_CHEST]), sub(lsh, rsh));
    CHILD(KIRE_J_CHEST, KIRE_J_NECK);
    W[KIRE_J_NECK] = kire_fit_align(V(0, 1, 0), V(1, 0, 0), sub(HC, P[KIRE_J_NECK]), sub(lear, rear));
    CHILD(KIRE_J_NECK, KIRE_J_HEAD);
    W[KIRE_J_HEAD] = kire_fit_align(V(1, 0, 0), V(0, 0, 1), sub(lear, rear), sub(nose, HC));
    solve_arms(T, s, st, W, P);
    solve_legs(T, s, st, W, P);
    st->have_prev = 1;
}
#undef OFF
#undef CHILD
