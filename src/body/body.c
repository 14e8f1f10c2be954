/*
 * body.c — the collision body of a humanoid skeleton: which joints carry
 * which part, and the parts' radii.
 *
 * Radii, metres, for a 1.70 m person (scale 1), from character rigs: the
 * AMP/ASE humanoid (nv-tlabs/ASE amp_humanoid.xml: head 0.095, torso 0.11,
 * pelvis 0.09, upper arm 0.045, lower arm 0.04, hand 0.04, thigh 0.055, shin
 * 0.05) and the PMX rigid bodies of MMD's trace model (upper arm 4.3 cm,
 * forearm 3.0, hand 2.6, trunk 7.6-8.3 cm, back of the head 9.7 cm;
 * ../shared/docs/mmd.md section 4). The trunk radius is the body's
 * front-to-back half depth, so a hand at the side of the chest is not "in"
 * it. The scale is the skeleton's arm and leg length against kire_body_default's
 * (0.55 m shoulder to wrist, 0.85 m hip to ankle: a 1.70 m adult).
 */
#define _GNU_SOURCE /* strcasestr */
#include "kire/body.h"
#include "kire/json.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

const char *const kire_body_part_names[KIRE_PART_COUNT] = {
    "head", "neck", "chest", "abdomen", "pelvis",
    "left_upper_arm", "left_forearm", "left_hand", "right_upper_arm", "right_forearm", "right_hand",
    "left_thigh", "left_shin", "left_foot", "right_thigh", "right_shin", "right_foot", "floor"};

static const float radius_avg[KIRE_PART_COUNT] = {
    0.095f, 0.050f, 0.105f, 0.095f, 0.090f,  /* head, neck, chest, abdomen, pelvis */
    0.045f, 0.037f, 0.032f, 0.045f, 0.037f, 0.032f,
    0.065f, 0.048f, 0.035f, 0.065f, 0.048f, 0.035f, 0};

void kire_collision_opts_default(kire_collision_opts *o)
{
    memset(o, 0, sizeof *o);
    o->build = KIRE_BODY_AVERAGE;
    o->radius_scale = 1;
    o->floor_y = NAN;
}

kire_status kire_collision_opts_load(const char *path, kire_collision_opts *o, kire_error *err)
{
    kire_json *j;
    kire_status st = kire_json_load(path, &j, err);
    if (st) return st;
    if (j->type != KIRE_JSON_OBJECT) st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: expected an object of part radii", path);
    for (size_t i = 0; !st && i < j->n; i++) {
        const kire_json *c = &j->child[i];
        int part = -1;
        for (int p = 0; p < KIRE_PART_FLOOR; p++)
            if (!strcmp(c->key, kire_body_part_names[p])) part = p;
        double r = kire_json_num(c, NAN);
        if (part < 0)
            st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: no body part '%.60s' (head, neck, chest, abdomen, pelvis, "
                                                      "left_forearm, ... right_foot)", path, c->key);
        else if (!(r >= 0.005 && r <= 0.5))
            st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: the radius of %s must be 0.005 to 0.5 m", path, c->key);
        else o->radius_m[part] = (float)r;
    }
    kire_json_free(j);
    return st;
}

static double len3f(const float *v) { return sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]); }

/* The head: a joint named head (not its top or end), nearest the root; MMD's 頭. */
static int find_head(const kire_skeleton *s)
{
    int best = -1, best_depth = 1 << 30;
    for (int j = 0; j < s->n_joints; j++) {
        const char *n = s->name[j], *ns = strrchr(n, ':');
        if (ns) n = ns + 1;
        int is_head = !strcmp(n, "頭") || (strcasestr(n, "head") && !strcasestr(n, "top") && !strcasestr(n, "end") &&
                                           !strcasestr(n, "nub") && !strcasestr(n, "site"));
        if (!is_head) continue;
        int depth = 0;
        for (int p = s->parent[j]; p >= 0; p = s->parent[p]) depth++;
        if (depth < best_depth) {
            best = j;
            best_depth = depth;
        }
    }
    return best;
}

static int first_child(const kire_skeleton *s, int j)
{
    if (j < 0) return -1;
    for (int c = 0; c < s->n_joints; c++)
        if (s->parent[c] == j) return c;
    return -1;
}

/* The lowest point of each foot (ankle, toe) over ref: the floor it stands on. */
static kire_status floor_of(const kire_motion *ref, const kire_collision_body *b, double *floor_y, kire_error *err)
{
    const int J = ref->skel.n_joints, F = ref->n_frames;
    float *wp = malloc((size_t)F * J * 3 * sizeof(float)), *wr = malloc((size_t)F * J * 4 * sizeof(float));
    if (!wp || !wr) {
        free(wp);
        free(wr);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    kire_motion_fk(ref, wp, wr);
    double lo = INFINITY;
    for (int f = 0; f < F; f++)
        for (int side = 0; side < 2; side++) {
            int part = side ? KIRE_PART_R_FOOT : KIRE_PART_L_FOOT;
            double p0[3], p1[3];
            if (!kire_collision_segment(b, &ref->skel, wp, wr, f, part, p0, p1)) continue;
            lo = fmin(lo, fmin(p0[1], p1[1]));
        }
    free(wp);
    free(wr);
    *floor_y = isfinite(lo) ? lo : 0;
    return KIRE_OK;
}

kire_status kire_collision_body_make(const kire_motion *m, const kire_motion *ref, const kire_collision_opts *opts, kire_collision_body *b,
                           kire_error *err)
{
    kire_collision_opts o;
    if (opts) o = *opts;
    else kire_collision_opts_default(&o);
    memset(b, 0, sizeof *b);
    const kire_skeleton *s = &m->skel;
    int n_found = 0;
    kire_status st = kire_limbs_find(s, o.limbs, b->limb, &n_found, err);
    if (st) return st;
    b->head = find_head(s);
    b->neck = b->head >= 0 ? s->parent[b->head] : -1;
    b->head_end = first_child(s, b->head);
    if (b->head >= 0 && s->has_end[b->head]) memcpy(b->head_end_site, s->end_offset[b->head], sizeof b->head_end_site);
    for (int side = 0; side < 2; side++) {
        const kire_limb *arm = &b->limb[side], *leg = &b->limb[2 + side];
        b->hand_tip[side] = arm->end >= 0 ? first_child(s, arm->end) : -1;
        b->toe[side] = leg->end >= 0 ? first_child(s, leg->end) : -1;
        if (arm->end >= 0 && s->has_end[arm->end]) memcpy(b->hand_end_site[side], s->end_offset[arm->end], 3 * sizeof(float));
        if (leg->end >= 0 && s->has_end[leg->end]) memcpy(b->toe_end_site[side], s->end_offset[leg->end], 3 * sizeof(float));
    }
    /* Size: the limbs against a 1.70 m adult's (kire_body_default: Kire's own skeleton is scale 1). */
    kire_body adult;
    kire_body_default(&adult);
    double sum = 0;
    int n = 0;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb *L = &b->limb[l];
        if (L->root < 0) continue;
        sum += (len3f(s->offset[L->mid]) + len3f(s->offset[L->end])) /
               (l < 2 ? adult.upper_arm + adult.forearm : adult.thigh + adult.shin);
        n++;
    }
    b->scale = n ? sum / n : 1;
    double k = b->scale * (o.radius_scale > 0 ? o.radius_scale : 1) *
               (o.build == KIRE_BODY_SLIM ? 0.85 : o.build == KIRE_BODY_BROAD ? 1.2 : 1.0);
    for (int p = 0; p < KIRE_PART_COUNT; p++)
        b->part[p].radius_m = o.radius_m[p] > 0 ? (float)(o.radius_m[p] * (o.radius_scale > 0 ? o.radius_scale : 1))
                                                : (float)(radius_avg[p] * k);
    int arms = b->limb[0].root >= 0 && b->limb[1].root >= 0, legs = b->limb[2].root >= 0 && b->limb[3].root >= 0;
    b->part[KIRE_PART_HEAD].present = b->head >= 0;
    b->part[KIRE_PART_NECK].present = b->head >= 0 && b->neck >= 0;
    b->part[KIRE_PART_CHEST].present = b->part[KIRE_PART_ABDOMEN].present = arms && legs;
    b->part[KIRE_PART_PELVIS].present = legs;
    for (int side = 0; side < 2; side++) {
        int base = side ? KIRE_PART_R_UPPERARM : KIRE_PART_L_UPPERARM, lb = side ? KIRE_PART_R_THIGH : KIRE_PART_L_THIGH;
        for (int i = 0; i < 3; i++) {
            b->part[base + i].present = b->limb[side].root >= 0;
            b->part[lb + i].present = b->limb[2 + side].root >= 0;
        }
    }
    b->part[KIRE_PART_FLOOR].present = legs;
    if (isfinite(o.floor_y)) b->floor_y = o.floor_y;
    else if ((st = floor_of(ref ? ref : m, b, &b->floor_y, err))) return st;
    return KIRE_OK;
}

/* ---- per-frame geometry ---- */

static void at(const float *wp, int J, int f, int j, double p[3])
{
    for (int c = 0; c < 3; c++) p[c] = wp[((size_t)f * J + j) * 3 + c];
}

/* Where a joint's extension points: its child, else its End Site, else on
 * along its bone by ext metres. */
static void tip_of(const kire_skeleton *s, const float *wp, const float *wr, int f, int j, int child, const float *end_site,
                   double ext, double out[3])
{
    const int J = s->n_joints;
    double p[3], d[3];
    at(wp, J, f, j, p);
    if (child >= 0) {
        at(wp, J, f, child, d);
        for (int c = 0; c < 3; c++) d[c] -= p[c];
    } else if (len3f(end_site) > 1e-6) {
        float v[3];
        kire_quat_rotate(&wr[((size_t)f * J + j) * 4], end_site, v);
        for (int c = 0; c < 3; c++) d[c] = v[c];
    } else {
        double q[3];
        at(wp, J, f, s->parent[j] >= 0 ? s->parent[j] : j, q);
        for (int c = 0; c < 3; c++) d[c] = p[c] - q[c];
    }
    double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int c = 0; c < 3; c++) out[c] = p[c] + (n > 1e-9 ? d[c] / n * ext : 0);
}

int kire_collision_segment(const kire_collision_body *b, const kire_skeleton *s, const float *wp, const float *wr, int f, int part,
                      double p0[3], double p1[3])
{
    if (part < 0 || part >= KIRE_PART_FLOOR || !b->part[part].present) return 0;
    const int J = s->n_joints;
    const double k = b->scale;
    double hl[3], hr[3], sl[3], sr[3], P[3], S[3];
    switch (part) {
    case KIRE_PART_HEAD: /* a sphere 9 cm up the head from its joint (the skull's base) */
        tip_of(s, wp, wr, f, b->head, b->head_end, b->head_end_site, 0.09 * k, p0);
        memcpy(p1, p0, sizeof(double) * 3);
        return 1;
    case KIRE_PART_NECK:
        at(wp, J, f, b->neck, p0);
        at(wp, J, f, b->head, p1);
        return 1;
    case KIRE_PART_PELVIS: /* across the hips, its middle half (the radius covers the rest) */
    case KIRE_PART_ABDOMEN:
    case KIRE_PART_CHEST:
        at(wp, J, f, b->limb[KIRE_LIMB_LEFT_FOOT].root, hl);
        at(wp, J, f, b->limb[KIRE_LIMB_RIGHT_FOOT].root, hr);
        if (part == KIRE_PART_PELVIS) {
            for (int c = 0; c < 3; c++) {
                p0[c] = hl[c] + 0.25 * (hr[c] - hl[c]);
                p1[c] = hl[c] + 0.75 * (hr[c] - hl[c]);
            }
            return 1;
        }
        at(wp, J, f, b->limb[KIRE_LIMB_LEFT_HAND].root, sl);
        at(wp, J, f, b->limb[KIRE_LIMB_RIGHT_HAND].root, sr);
        for (int c = 0; c < 3; c++) {
            P[c] = 0.5 * (hl[c] + hr[c]);
            S[c] = 0.5 * (sl[c] + sr[c]);
        }
        /* The trunk from the hips' middle to below the shoulders' (the cap ends at their line). */
        double u0 = part == KIRE_PART_ABDOMEN ? 0.1 : 0.5, u1 = part == KIRE_PART_ABDOMEN ? 0.5 : 0.8;
        for (int c = 0; c < 3; c++) {
            p0[c] = P[c] + u0 * (S[c] - P[c]);
            p1[c] = P[c] + u1 * (S[c] - P[c]);
        }
        return 1;
    default:
        break;
    }
    /* Limb parts: upper, lower, end, for arms (left, right) then legs. */
    int idx = part - KIRE_PART_L_UPPERARM, side = (idx / 3) % 2, is_leg = part >= KIRE_PART_L_THIGH;
    if (is_leg) {
        idx = part - KIRE_PART_L_THIGH;
        side = idx / 3;
    }
    int seg = idx % 3;
    const kire_limb *L = &b->limb[(is_leg ? 2 : 0) + side];
    if (seg == 0) {
        at(wp, J, f, L->root, p0);
        at(wp, J, f, L->mid, p1);
    } else if (seg == 1) {
        at(wp, J, f, L->mid, p0);
        at(wp, J, f, L->end, p1);
    } else if (!is_leg) { /* the hand: 8 cm from the wrist toward the fingers */
        at(wp, J, f, L->end, p0);
        tip_of(s, wp, wr, f, L->end, b->hand_tip[side], b->hand_end_site[side], 0.08 * k, p1);
    } else { /* the foot: ankle to toe */
        at(wp, J, f, L->end, p0);
        if (b->toe[side] >= 0) at(wp, J, f, b->toe[side], p1);
        else tip_of(s, wp, wr, f, L->end, -1, b->toe_end_site[side], 0.12 * k, p1);
    }
    return 1;
}
