/*
 * solve.c — the whole-clip solve: every frame of the clip at once, from
 * the tracked landmarks to 33 target points per frame (world axes: X right,
 * Y up, Z toward the camera; metres), which the per-frame solver
 * (frame.c) turns into joint rotations with exact bone lengths.
 *
 * Stages, in order (each a small function over whole arrays):
 *  1. camera-frame points: the image landmarks and the metric world
 *     landmarks (hip-relative);
 *  2. a landmark lost for a frame put back; left/right repair (within each
 *     shot: cuts.c finds where the person jumps across the picture, and no
 *     stage below smooths across a cut):
 *     stretches where the body turns half round between two frames (faster
 *     than anyone turns: BlazePose mistaking front for back) are turned
 *     back; stretches where BlazePose exchanged the legs' labels (told
 *     from where the feet were in the picture, wherever they lie apart)
 *     are exchanged back; then a limb (or the whole body) whose
 *     labels swapped since the previous frame is swapped back; a foot lost
 *     for a few frames bridged from where it was seen to where it is seen
 *     next; the world's
 *     up as the camera sees it, from the body's mean ankles-to-shoulders
 *     direction; each frame's root from a pinhole fit of the image
 *     landmarks against the world landmarks;
 *  3. the root's depth smoothed hard (it is the noisiest), then each point
 *     pulled toward its image ray (robust: a landmark far from its 3D
 *     estimate pulls less) so the skeleton lies on the video;
 *  4. the clip turned upright about the camera's centre (the picture kept;
 *     the camera's rotation in kire_fit_info.camera); the root trajectory and
 *     the hip-relative points smoothed over the whole clip by a banded solve
 *     (smooth.c) whose cutoff rises with the point's speed: holds lose their
 *     tremble, a punch keeps its peak; where the person travels in depth
 *     (or across the picture), the floor under the footprints levels the
 *     hips' path and gives the camera's true pitch (or roll): the part of
 *     the turn that was BlazePose's lean;
 *  5. the floor from the feet's lowest points, each shot on its own (a cut
 *     can move the camera, or find someone else on higher ground); heel and
 *     toe contacts with hysteresis, none across a cut, a planted foot that
 *     BlazePose stops seeing held while the other is off the floor, a run
 *     in which a foot stands in two places split in two; the floor raised
 *     to where the planted feet stand (a planted foot pulled down onto the
 *     lowest points stretched its leg straight); planted feet locked
 *     where they stand and on the floor, the correction eased in and out
 *     and smoothed (no jolt where a lock starts or ends); no foot below the
 *     floor; each shot turned and moved over the floor to go on from where
 *     and as the one before it left off (the camera of each in
 *     kire_fit_info.shot_turn_deg and .shot_shift).
 */
#include "fit_internal.h"
#include "smooth.h"

#include <stdlib.h>
#include <string.h>

#define N33 KIRE_POSE_N
/* Cutoff (Hz) of the root trajectory, and of the body's following its planted feet
 * (slow: each new contact's anchor carries its own depth error). */
#define ROOT_MAX_HZ 3.0
#define FOLLOW_FEET_HZ 1.0
/* The legs' (knees to toes) cutoff at smooth_speed, as a share of the arms'
 * and the head's: BlazePose's legs tremble most, and a foot that trembles
 * cannot be seen to stand still (the contacts). Faster, it rises to the
 * arms' fast cutoff (FAST_HZ_SHARE) at twice smooth_speed (adaptive_lambda):
 * a kick is no tremble, and keeps its peak speed. Over the 15 ground-truth
 * clips, from 2/3 down to 0.45 the feet slide less, tremble less and float
 * less at every step, and PA-MPJPE rises, slowly to 0.55 and faster below
 * it (README, step 5). */
#define LEG_MAX_SHARE 0.55
/* A point moving at twice smooth_speed or faster (3 m/s: a punch, a kick, a
 * hand flung out) is smoothed at this multiple of smooth_max_hz, so the
 * cutoff that stills a dancing hand's tremble does not dull its fastest
 * moves. Over the 17 ground-truth clips, at smooth_max_hz 5 Hz, fast
 * cutoffs of 5 / 6 / 6.5 / 7 / 7.5 / 8 Hz give Kire's figure's hand peak
 * 0.79 / 0.84 / 0.85 / 0.87 / 0.88 / 0.89 of the truth's (mean of its two
 * clips) and a mean acceleration error of 8.16 / 8.23 / 8.30 / 8.33 / 8.37
 * / 8.42 mm/frame^2 (the fast cutoff lets BlazePose's wrist glitches
 * through too); 6 Hz with no rise (until 2026-12-25) gave 0.86 and 9.06
 * (README, step 5). */
#define FAST_HZ_SHARE 1.4
/* The shoulders at the legs' cutoff too, relative to the hips and turned with them: relative to
 * the hips they move as the torso bends and twists, never as fast as a hand, and BlazePose's tremble
 * there turned the whole chest (the shoulders 1.8-3.6 times the truth's jitter on the mocap kick and
 * dance at the arms' cutoff, 0.8-1.3 times at the legs'). Turned with the hips' line first (its
 * heading as it came, back by its heading smoothed), a spin stays one body: smoothed in the world's
 * axes, where BlazePose's hips turn half round in a frame on the kick (heavy model), the shoulders
 * lagged a frame and the torso twisted 175 degrees for one or two frames. Over the 15 ground-truth
 * clips, the shoulders at the arms' cutoff / at the legs' / at the legs' turned with the hips:
 * jitter 6.31 / 5.35 / 5.58 mm/frame^3, PA-MPJPE 83.47 / 83.43 / 83.44 mm (README, step 5). */
static int is_shoulder(int k)
{
    return k == KIRE_LM_LEFT_SHOULDER || k == KIRE_LM_RIGHT_SHOULDER;
}
/* The speed that sets the legs' cutoff is read through a first pass at
 * this share of the arms' (2 Hz at smooth_max_hz 5 Hz): a kick is short,
 * and read through a slower pass it reads slower, its cutoff rises less and
 * its peak is smoothed away: test_fit's 7 m/s kick keeps 1.01 / 0.95 /
 * 0.80 / 0.55 of its peak speed at 2 / 1.92 / 1.83 / 1.67 Hz. */
#define LEG_SPEED_SHARE 0.8
/* The hands' points (index, pinky and thumb) are smoothed as offsets from
 * their wrist, and the face's (nose, eyes, ears, mouth) from the
 * shoulders' midpoint, scaled to this lever (m) so the speed that sets
 * their cutoff is their turn's: smoothed with the arm, a hand's points
 * moved as fast as the arm and kept a fast arm's cutoff, and the 8 cm
 * from wrist to knuckles turned BlazePose's few millimetres of tremble
 * into a hand trembling 2.4 times as fast as the truth's (README, step 5). */
#define END_LEVER_M 0.3
/* A foot moving in the picture this many times faster than the other, and faster than SWING_ON
 * (body heights a second; SWING_OFF to let a planted one go), is swinging (detect_contact). */
#define SWING_RATIO 2.5
#define SWING_ON 0.2
#define SWING_OFF 0.4
/* A foot goes from one footprint to the next at this speed over the floor or slower, on average
 * (m/s; a walk's swing averages about 3.5, a sprint's about 6), where it moved SWING_PICTURE body
 * heights or more in the picture between them (space_footprints). At 4 m/s the mocap walk from the
 * front slid more (7.2 -> 9.0 mm/frame) and the salsa too (4.0 -> 4.7); at 6 neither moved, and
 * the walk's acceleration error fell 7.29 -> 6.71 mm/frame^2. */
#define SWING_MPS 6.0
#define SWING_PICTURE 0.04
/* A planted foot seen at under HOLD_SEEN (any of ankle, heel and toe, on the frame or the next two)
 * while the other foot is off the floor stays planted (hold_unseen): in its run it is not let go as
 * its landmark rises (CONTACT_UNSEEN), and where its run ends it is held on (CONTACT_HELD, not
 * counted in its footprint) for up to HOLD_MAX_S while its footprint lies within HOLD_REACH of the
 * leg's length from its hip. The salsa from the front: its standing right foot, lost behind the
 * stepping left at 0.2 to 0.5, went 45 px up and across with it, 14 cm up in the world, and slid
 * 430 mm over 40 frames (the clip's slide 4.00 -> 2.76 mm/frame); at 0.4 or 0.6, a reach of 0.9
 * or 1.2, or 0.5 s, the 17 ground-truth clips' figures are the same within 0.1; held whatever the
 * other foot does, the walk from the front slid more (7.0 -> 7.6) and the salsa at 35 degrees too. */
#define HOLD_SEEN 0.5
#define HOLD_REACH 1.0
#define HOLD_MAX_S 1.0
#define CONTACT_UNSEEN 2
#define CONTACT_HELD 3
/* Spread of the footprints (m) from which the floor's slope is trusted at all, and wholly. */
#define FLOOR_SPREAD_MIN 0.5
#define FLOOR_SPREAD_FULL 1.0
/* Height (m over the floor) at which a planted heel or toe is let go. */
#define CONTACT_H_OFF 0.18
/* A contact let go for less than this (s) and planted again was never let go: no foot steps in
 * a frame, and each run gets its own footprint, so one frame's doubt (the walk toward the camera,
 * where the world's feet move with the body) moved the foot 0.4 m between two (detect_contact). */
#define CONTACT_GAP_S 0.05
/* A lock eases in and out over half the gap to the point's next contact (at least 0.1 s, at most
 * this, s): the foot leaves one footprint and reaches the next over its whole swing, not in three
 * frames (contact_correction). */
#define LOCK_EASE_MAX_S 0.5
/* A shot (between cuts) with at least this much of the person (s) stands on a floor of its own
 * (shots_on_floor): a cut can move the camera, or the tracker find someone else standing higher, and
 * one floor for the clip held a shot's feet in the air or under the ground (the sports2d clip: a man
 * on a roof for 5.6 s, then people walking below him; his hips 2.5 m over their floor). */
#define SHOT_FLOOR_S 0.5
/* Frames either side of a cut whose body heading is matched across it (shots_go_on). */
#define SHOT_HEADING_FRAMES 3
/* BlazePose can take a person's front for their back: every label swaps and, where it took the
 * picture's depth the wrong way round too, the body is mirrored front to back (relabel_facing).
 * What a relabelled frame costs and a change between labellings (m^2, against the summed squared
 * moves of 13 points between frames: about a frame of BlazePose's tremble; 0.01 to 0.02 relabel
 * the same frames on every ground-truth clip; at 0.005 the walk from the side was relabelled too
 * and slid 16 mm a frame, at 0.03 the mocap dance at 35 degrees was left as it came).
 * A run of relabelled frames is kept only where it mends a turn past FACING_TURN (radians) that
 * BlazePose's own shoulders or hips make between two frames at one of its ends, and makes none
 * (drop_unturned_runs): a run that starts and ends in the side view, where a mirrored body turns
 * smoothly into the given one, has nothing to tell it from the labels as given (the sports2d
 * clip's walk from the side: 13 frames, and 3). */
#define FACING_RELABEL_COST 0.015
#define FACING_CHANGE_COST 0.01
#define FACING_TURN (M_PI / 2)
/* The planted frames' weight when a foot's lock correction is smoothed (settle_correction). */
#define SETTLE_HOLD 100.0
/* The legs' labels are told only where they lie apart in the picture (the mean distance of
 * knees, ankles, heels and toes, in body heights); a labelling follows on from the frame before
 * (within LIMB_LINK_S seconds) as the same or swapped where the other costs 1 / LIMB_SWAP_RATIO
 * times as much; a chain of such links is relabelled only if it spans LIMB_CHAIN_S seconds and
 * one labelling holds on three quarters of its frames or more (relabel_legs). */
#define LIMB_APART 0.15
#define LIMB_SWAP_RATIO 0.25
#define LIMB_LINK_S 0.3
#define LIMB_CHAIN_S 0.5
/* Where that cost cannot tell (a foot swung past the other between the two frames), the foot that
 * stood still tells: a labelling under which one foot (ankle, heel, toe) moved less than
 * LIMB_STILL body heights, and less than LIMB_STILL_RATIO of the nearest the other labelling
 * leaves either foot, links the frames (limb_still_link). */
#define LIMB_STILL 0.1
#define LIMB_STILL_RATIO 0.25
/* A landmark that leaves for one frame and comes back (SPIKE_BODY body heights or more from the
 * middle of its places either side, which lie nearer each other than that), seen at under
 * SPIKE_SEEN there, is BlazePose losing it (the mocap dance from the front: the left foot, at
 * 0.37, 90 px up at its knee for a frame while the right one stepped where it had stood, which
 * told the legs' labels swapped for the 23 frames before): it is put back between its neighbours,
 * in the picture and the world (repair_spikes). */
#define SPIKE_BODY 0.15
#define SPIKE_SEEN 0.5
/* A foot seen at under LOST_SEEN (its three points' mean), for up to LOST_MAX_S between frames
 * where it is seen at SPIKE_SEEN or more, is lost: it goes straight from one to the other
 * (bridge_lost_feet). The salsa at 35 degrees: its left foot, at 0.02 to 0.3 for 5 frames,
 * thrown about 50 px a frame while it landed (slide 4.22 -> 3.13 mm/frame). From 0.1 to 0.2 the
 * 17 ground-truth clips' figures are the same within 0.03 mm; at 0.05 the salsa's foot is left as
 * it came, at 0.3 the walk from the side, whose far foot is seen at 0.3 to 0.6 all through, had its
 * legs' labels swapped on 4 frames and slid 13.7 mm/frame. */
#define LOST_SEEN 0.15
#define LOST_MAX_S 0.2
/* A contact run whose point stands still for STEP_WINDOW_S (s) before and after a frame, in two
 * places STEP_PICTURE body heights apart in the picture (each place's spread under STEP_STILL of
 * that) and STEP_WORLD metres apart over the floor, is two footprints (split_steps); the foot must
 * be seen (SPIKE_SEEN) and stand STEP_APART body heights from the other foot in the picture around
 * the step, and the other foot must not step further at the same time. The MMD dance's footwork
 * (small steps, shuffles, pivots under the let-go height): its left foot planted 120 frames through
 * ten true contacts; PA-MPJPE 65.6 -> 60.5 mm from the front, the Blender walks at 35 degrees (played
 * in place: their feet slide back as on a treadmill) 11 mm less; 100 steps taken on the 17
 * ground-truth clips, 3 within a true contact. Over 0.03-0.06 body heights, 0.05-0.12 m,
 * 0.2-0.33 s and 0.02-0.06 body heights the 17 clips' mean PA-MPJPE (81.7 without) stays within
 * 79.0-79.8 mm and their mean foot sliding within 0.1 mm/frame; the spread is what tells a step
 * from a foot BlazePose drags about: at 0.2 the gain in PA-MPJPE halves, at 0.4 the sliding rises
 * 0.1 mm/frame, with no such test 0.6. */
#define STEP_WINDOW_S 0.25
#define STEP_MIN_S 0.1
#define STEP_PICTURE 0.04
#define STEP_STILL 0.3
#define STEP_WORLD 0.08
#define STEP_APART 0.03
/* A contact run's start moves back, by up to LAND_BACK_S, over frames in
 * which its point (heel or toe) stands still in the picture as it came,
 * moving less than LAND_STILL body heights per second from the frame
 * before (detect_contact's stillness in the picture, vi_on), seen at
 * SPIKE_SEEN or more and under CONTACT_H_OFF, no nearer than 0.1 s to the
 * point's run before, and not where space_footprints made the run take
 * hold later: the contacts are read from the smoothed points, and
 * smoothing spreads a foot's stop over the frames about it, so a run took
 * hold a frame or two after the foot had landed and the foot slid into its
 * footprint (the walk from the side: 65 % of its sliding in the first
 * three frames of the truth's contacts). The picture, sharper in time,
 * shows the stop. Over the 17 ground-truth clips (means), foot sliding
 * 2.17 -> 1.92 mm/frame (the walk from the side 4.92 -> 3.33, from the
 * front 5.14 -> 3.96), PA-MPJPE 79.05 -> 79.03 mm, floating 1.39 -> 1.63
 * (the walk from the front 5.5 -> 9.9: its feet now stand lower where they
 * land, and floating counts from each foot's own lowest 5 %); back by up
 * to 1 / 2 / 3 frames at 30 fps, sliding 1.97 / 1.92 / 1.92 and floating
 * 1.34 / 1.63 / 1.59 mm; still under 0.3 / 0.5 / 0.7 body heights per
 * second, sliding 1.98 / 1.92 / 1.90 and PA-MPJPE 79.03 / 79.03 / 79.11.
 * The runs' ends moved on the same way (alone, 3 frames) slid more (2.22:
 * a heel stands still in the picture as it peels off the floor) and are
 * left. */
#define LAND_BACK_S 0.07
#define LAND_STILL 0.5

/* Each foot's points: ankle, heel, toe (left, right). */
static const int foot_points[2][3] = {{KIRE_LM_LEFT_ANKLE, KIRE_LM_LEFT_HEEL, KIRE_LM_LEFT_FOOT_INDEX},
                                      {KIRE_LM_RIGHT_ANKLE, KIRE_LM_RIGHT_HEEL, KIRE_LM_RIGHT_FOOT_INDEX}};

static const int swap_pairs[16][2] = {{1, 4}, {2, 5}, {3, 6}, {7, 8}, {9, 10}, {11, 12}, {13, 14}, {15, 16},
                                      {17, 18}, {19, 20}, {21, 22}, {23, 24}, {25, 26}, {27, 28}, {29, 30}, {31, 32}};
/* Limb groups that swap on their own, as ranges of swap_pairs. */
static const int limb_group[4][2] = {{6, 11}, {12, 16}, {0, 16}, {11, 16}}; /* arms, legs, whole body, hips and legs */

typedef struct clip {
    int n;                 /* source frames first..last */
    double fps;
    const uint8_t *present;
    const uint8_t *cut;    /* [n] 1: a new shot starts here (cuts.c); nothing is smoothed across */
    v3 *P;                 /* [n][33] points (camera axes, then world axes) */
    float (*px)[2];        /* [n][33] image landmarks (px) */
    float *vis;            /* [n][33] visibility */
    double focal, cx, cy;  /* pinhole camera (px) */
    v3 cam;                /* camera centre in the world axes (once converted to them) */
    const double *shot_floor; /* NULL, or [n] each frame's shot's floor over the first shot's (m; footprints) */
    v3 *shift;             /* NULL (no cuts), or [n] how far each frame's shot was moved in the world (m), */
    double *turn;          /* after turning it about the vertical by this (radians; turn_y) */
} clip;

static void swap_labels(clip *c, int i, int group)
{
    for (int p = limb_group[group][0]; p < limb_group[group][1]; p++) {
        int a = i * N33 + swap_pairs[p][0], b = i * N33 + swap_pairs[p][1];
        v3 t = c->P[a];
        c->P[a] = c->P[b], c->P[b] = t;
        float u0 = c->px[a][0], u1 = c->px[a][1], vv = c->vis[a];
        c->px[a][0] = c->px[b][0], c->px[a][1] = c->px[b][1], c->vis[a] = c->vis[b];
        c->px[b][0] = u0, c->px[b][1] = u1, c->vis[b] = vv;
    }
}

static int cmpd(const void *a, const void *b);
static double body_pixels(const clip *c, double *buf);

/* Hip-relative point k of frame i. */
static v3 rel_point(const clip *c, int i, int k)
{
    return sub(c->P[i * N33 + k], mid(c->P[i * N33 + KIRE_LM_LEFT_HIP], c->P[i * N33 + KIRE_LM_RIGHT_HIP]));
}

/* The median, over the present frames within h of i (i itself left out),
 * of each hip-relative point of a group: what the labels say around i. */
static void group_reference(const clip *c, int i, int h, int group, v3 *ref, double *buf)
{
    int lo = i - h < 0 ? 0 : i - h, hi = i + h >= c->n ? c->n - 1 : i + h, r = 0;
    for (int j = i; j > lo; j--) /* within i's shot */
        if (c->cut[j]) lo = j;
    for (int j = i + 1; j <= hi; j++)
        if (c->cut[j]) hi = j - 1;
    for (int p = limb_group[group][0]; p < limb_group[group][1]; p++)
        for (int side = 0; side < 2; side++, r++) {
            int k = swap_pairs[p][side];
            double *v[3] = {buf, buf + 2 * h + 1, buf + 4 * h + 2};
            int m = 0;
            for (int j = lo; j <= hi; j++) {
                if (j == i || !c->present[j]) continue;
                v3 q = rel_point(c, j, k);
                v[0][m] = q.x, v[1][m] = q.y, v[2][m] = q.z;
                m++;
            }
            for (int d = 0; d < 3; d++) qsort(v[d], (size_t)m, sizeof(double), cmpd);
            ref[r] = m ? V(v[0][m / 2], v[1][m / 2], v[2][m / 2]) : rel_point(c, i, k);
        }
}

/* Squared distance of a group's points from the reference, kept or swapped. */
static double group_cost(const clip *c, int i, const v3 *ref, int group, int swapped)
{
    double s = 0;
    int r = 0;
    for (int p = limb_group[group][0]; p < limb_group[group][1]; p++)
        for (int side = 0; side < 2; side++, r++) {
            int k = swap_pairs[p][swapped ? 1 - side : side];
            v3 d = sub(rel_point(c, i, k), ref[r]);
            s += dot(d, d);
        }
    return s;
}

enum { FACING_GIVEN, FACING_SWAPPED, FACING_MIRRORED, FACING_STATES };

/* Hip-relative world point k of frame i under a labelling: as given, its
 * left and right labels swapped, or swapped and mirrored along the depth. */
static v3 facing_point(const clip *c, int i, int labelling, int k)
{
    if (labelling != FACING_GIVEN)
        for (int p = 0; p < 16; p++)
            if (swap_pairs[p][0] == k || swap_pairs[p][1] == k) {
                k = swap_pairs[p][swap_pairs[p][0] == k];
                break;
            }
    v3 q = rel_point(c, i, k);
    if (labelling == FACING_MIRRORED) q.z = -q.z;
    return q;
}

/* The moves (squared, m^2, weighted by visibility) of the nose, shoulders,
 * elbows, wrists, hips, knees and ankles from frame b labelled lb to frame
 * a labelled la. */
static double facing_move(const clip *c, int a, int la, int b, int lb)
{
    static const int points[13] = {KIRE_LM_NOSE,        KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER, KIRE_LM_LEFT_ELBOW,
                                   KIRE_LM_RIGHT_ELBOW, KIRE_LM_LEFT_WRIST,    KIRE_LM_RIGHT_WRIST,    KIRE_LM_LEFT_HIP,
                                   KIRE_LM_RIGHT_HIP,   KIRE_LM_LEFT_KNEE,     KIRE_LM_RIGHT_KNEE,     KIRE_LM_LEFT_ANKLE,
                                   KIRE_LM_RIGHT_ANKLE};
    double e = 0;
    for (int t = 0; t < 13; t++) {
        v3 d = sub(facing_point(c, a, la, points[t]), facing_point(c, b, lb, points[t]));
        e += fmin(c->vis[a * N33 + points[t]], c->vis[b * N33 + points[t]]) * dot(d, d);
    }
    return e;
}

/* The larger turn (radians, about the vertical) of the shoulders' and the
 * hips' left-to-right lines from frame b labelled lb to frame a labelled la. */
static double facing_turn(const clip *c, int a, int la, int b, int lb)
{
    static const int line[2][2] = {{KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER}, {KIRE_LM_LEFT_HIP, KIRE_LM_RIGHT_HIP}};
    double turn = 0;
    for (int p = 0; p < 2; p++) {
        v3 u = sub(facing_point(c, a, la, line[p][0]), facing_point(c, a, la, line[p][1]));
        v3 v = sub(facing_point(c, b, lb, line[p][0]), facing_point(c, b, lb, line[p][1]));
        u.y = v.y = 0;
        turn = fmax(turn, acos(fmax(-1, fmin(1, dot(unit(u), unit(v))))));
    }
    return turn;
}

/* The present frame linked to frame i from before it (within 0.1 s, in one shot), or -1. */
static int facing_link(const clip *c, int i)
{
    int gap = (int)lround(0.1 * c->fps), b = i - 1;
    while (b >= 0 && !c->present[b]) b--;
    if (b < 0 || !c->present[i] || i - b > (gap > 1 ? gap : 1)) return -1;
    for (int j = b + 1; j <= i; j++)
        if (c->cut[j]) return -1;
    return b;
}

/* Whether the run's end from frame b to frame a turns past FACING_TURN
 * as given, and under the labellings chosen (b or a < 0: no end). */
static void run_end(const clip *c, const uint8_t *labelling, int a, int b, int *given, int *chosen)
{
    if (a < 0 || b < 0) return;
    *given |= facing_turn(c, a, FACING_GIVEN, b, FACING_GIVEN) > FACING_TURN;
    *chosen |= facing_turn(c, a, labelling[a], b, labelling[b]) > FACING_TURN;
}

/* Runs of relabelled frames (labelling[i] != FACING_GIVEN) go back to the
 * labels as given unless BlazePose's shoulders or hips turn past
 * FACING_TURN at one of the run's ends as given, and at neither under the
 * labellings chosen: a relabelling mends a turn no one makes and makes
 * none itself (a body near the side view mirrored; one swapped where
 * BlazePose swapped it). Swapped alone, a frame standing square to the
 * camera moves its points little (left and right lie near each other)
 * but turns half round: the lite model's first, jumbled frames of the
 * mocap dance had five frames relabelled so, and 14 mm/f^3 of jitter. */
static void drop_unturned_runs(const clip *c, uint8_t *labelling)
{
    for (int i = 0, j; i < c->n; i = j) {
        for (j = i + 1; j < c->n && !labelling[j] == !labelling[i]; j++) ;
        if (!labelling[i]) continue;
        int first = i, last = j - 1, next = j, given = 0, chosen = 0;
        while (first < last && !c->present[first]) first++;
        while (last > first && !c->present[last]) last--;
        while (next < c->n && !c->present[next]) next++;
        run_end(c, labelling, first, facing_link(c, first), &given, &chosen);
        if (next < c->n && facing_link(c, next) == last) run_end(c, labelling, next, last, &given, &chosen);
        if (!given || chosen) memset(labelling + i, FACING_GIVEN, (size_t)(j - i));
    }
}

/* Stage 2a. BlazePose can take a person's front for their back for a
 * stretch of frames (a figure turning its back, a walk toward the camera):
 * every label swaps, and the picture's depth is taken the wrong way round
 * (the body mirrored front to back, as on the mocap dance at 35 degrees,
 * where the dancer turns her back through the side view and BlazePose
 * turns her the other way, to face the camera, until it jumps back 130
 * degrees in a frame 18 frames later) or not (the walk toward the camera).
 * Each frame is labelled as given, swapped or swapped and mirrored, the
 * choice over the whole clip by dynamic programming: the points' moves
 * between linked frames (facing_move), FACING_RELABEL_COST a relabelled
 * frame and FACING_CHANGE_COST a change; then a run that mends none of
 * BlazePose's own quarter turns in a frame, or makes one, is dropped
 * (drop_unturned_runs). A real turn, however fast, moves the points less
 * as given than relabelled. Which side of one of BlazePose's quarter turns
 * is wrong, nothing but the labels' being right most of the time tells:
 * the shorter run is relabelled (on the mocap kick at 35 degrees
 * BlazePose lags a spin by four frames and catches up in one, and the four
 * after it are relabelled, wrongly). buf holds 3 n doubles; returns the
 * frames relabelled. */
static int relabel_facing(clip *c, double *buf)
{
    int n = c->n, relabelled = 0;
    uint8_t *from = malloc((size_t)n * (FACING_STATES + 1)), *labelling = from ? from + (size_t)n * FACING_STATES : NULL;
    double *cost = buf; /* [n][FACING_STATES]: the cheapest labelling up to frame i, frame i labelled s */
    if (!from) return 0;
    for (int i = 0; i < n; i++) {
        int b = facing_link(c, i);
        for (int s = 0; s < FACING_STATES; s++) {
            double best = 1e300;
            for (int q = 0; q < FACING_STATES; q++) {
                double t = (i ? cost[(i - 1) * FACING_STATES + q] : 0) + (q != s ? FACING_CHANGE_COST : 0);
                if (b >= 0) t += facing_move(c, i, s, b, q);
                if (t < best) best = t, from[i * FACING_STATES + s] = (uint8_t)q;
            }
            cost[i * FACING_STATES + s] = best + (s != FACING_GIVEN && c->present[i] ? FACING_RELABEL_COST : 0);
        }
    }
    int s = FACING_GIVEN;
    for (int q = 1; q < FACING_STATES; q++)
        if (cost[(n - 1) * FACING_STATES + q] < cost[(n - 1) * FACING_STATES + s]) s = q;
    for (int i = n - 1; i >= 0; s = from[i * FACING_STATES + s], i--) labelling[i] = (uint8_t)s;
    drop_unturned_runs(c, labelling);
    for (int i = 0; i < n; i++) {
        if (!labelling[i] || !c->present[i]) continue;
        swap_labels(c, i, 2), relabelled++;
        if (labelling[i] == FACING_MIRRORED) {
            double z = 2 * mid(c->P[i * N33 + KIRE_LM_LEFT_HIP], c->P[i * N33 + KIRE_LM_RIGHT_HIP]).z;
            for (int k = 0; k < N33; k++) c->P[i * N33 + k].z = z - c->P[i * N33 + k].z;
        }
    }
    free(from);
    return relabelled;
}

/* Whether a group's left and right points lie apart in the picture, on
 * average LIMB_APART body heights or more (body_px: pixels). */
static int limbs_apart(const clip *c, int group, int i, double body_px)
{
    double d = 0;
    int m = 0;
    for (int p = limb_group[group][0]; p < limb_group[group][1]; p++, m++) {
        const float *l = c->px[i * N33 + swap_pairs[p][0]], *r = c->px[i * N33 + swap_pairs[p][1]];
        d += hypot(l[0] - r[0], l[1] - r[1]);
    }
    return d / m / body_px >= LIMB_APART;
}

/* The mean visibility of the foot on `side` on frame i (ankle, heel, toe), or -1 where the person is missing. */
static double foot_seen(const clip *c, int i, int side)
{
    const int *f = foot_points[side];
    return c->present[i] ? (c->vis[i * N33 + f[0]] + c->vis[i * N33 + f[1]] + c->vis[i * N33 + f[2]]) / 3 : -1;
}

/* A foot lost on frames [a, b) (seen at under LOST_SEEN at a and under SPIKE_SEEN through to b,
 * at SPIKE_SEEN or more on frames a - 1 and b; no cut between; at most LOST_MAX_S) goes straight
 * from where it was seen last to where it is seen next, in the picture and the world: BlazePose's
 * guess there throws it about (the salsa at 35 degrees: the left foot, seen at 0.02 to 0.3, 50 px
 * a frame for 5 frames while it stood). Hands are left as they came: a lost hand is often a fast
 * one (the kick: bridged, its arm's acceleration error rose). After the left/right repair, which
 * reads the landmarks as they came: bridged before it, the kick from the front (heavy model) had
 * its legs' labels exchanged on 59 frames. */
static void bridge_lost_feet(clip *c)
{
    int most = (int)lround(LOST_MAX_S * c->fps);
    for (int side = 0; side < 2; side++)
        for (int a = 1; a < c->n; a++) {
            double s = foot_seen(c, a, side);
            if (s < 0 || s >= LOST_SEEN || foot_seen(c, a - 1, side) < SPIKE_SEEN) continue;
            int b = a, cut = 0;
            while (b < c->n && b - a <= most && (s = foot_seen(c, b, side)) >= 0 && s < SPIKE_SEEN) cut |= c->cut[b++];
            if (b >= c->n || b - a > most || foot_seen(c, b, side) < SPIKE_SEEN || (cut | c->cut[b])) continue;
            for (int j = 0; j < 3; j++) {
                int q = foot_points[side][j];
                const float *x0 = c->px[(a - 1) * N33 + q], *x1 = c->px[b * N33 + q];
                for (int i = a; i < b; i++) {
                    double u = (double)(i - a + 1) / (b - a + 1);
                    c->px[i * N33 + q][0] = (float)(x0[0] + u * (x1[0] - x0[0]));
                    c->px[i * N33 + q][1] = (float)(x0[1] + u * (x1[1] - x0[1]));
                    c->P[i * N33 + q] = lerp3(c->P[(a - 1) * N33 + q], c->P[b * N33 + q], u);
                }
            }
            a = b;
        }
}

/* Stage 1b. Every landmark that leaves for one frame and comes back, seen
 * at under SPIKE_SEEN, put back halfway between its neighbours (image
 * and hip-relative world points; its visibility kept); body_px: pixels. */
static void repair_spikes(clip *c, double body_px)
{
    double lim = SPIKE_BODY * body_px;
    for (int i = 1; i + 1 < c->n; i++) {
        if (!c->present[i - 1] || !c->present[i] || !c->present[i + 1] || c->cut[i] || c->cut[i + 1]) continue;
        for (int k = 0; k < N33; k++) {
            const float *a = c->px[(i - 1) * N33 + k], *b = c->px[(i + 1) * N33 + k];
            float *x = c->px[i * N33 + k];
            double mx = 0.5 * (a[0] + b[0]), my = 0.5 * (a[1] + b[1]);
            if (c->vis[i * N33 + k] >= SPIKE_SEEN || hypot(a[0] - b[0], a[1] - b[1]) >= lim || hypot(x[0] - mx, x[1] - my) <= lim)
                continue;
            x[0] = (float)mx, x[1] = (float)my;
            c->P[i * N33 + k] = mid(c->P[(i - 1) * N33 + k], c->P[(i + 1) * N33 + k]);
        }
    }
}

/* How far (squared image distances, summed) a group's points at frame i,
 * labelled as given (e[0]) or swapped (e[1]), lie from where frame b puts
 * them: standing where they were, or moving on at their speed from frame
 * a = b - 1 when a >= 0; the nearer of the two. */
static void limb_miss(const clip *c, int group, int a, int b, int i, double e[2])
{
    for (int s = 0; s < 2; s++) {
        double still = 0, moving = 0;
        for (int p = limb_group[group][0]; p < limb_group[group][1]; p++)
            for (int side = 0; side < 2; side++) {
                const float *x = c->px[b * N33 + swap_pairs[p][side]], *y = c->px[i * N33 + swap_pairs[p][s ? 1 - side : side]];
                const float *w = a >= 0 ? c->px[a * N33 + swap_pairs[p][side]] : x;
                double dx = y[0] - x[0], dy = y[1] - x[1], vx = (x[0] - w[0]) * (i - b), vy = (x[1] - w[1]) * (i - b);
                still += dx * dx + dy * dy, moving += (dx - vx) * (dx - vx) + (dy - vy) * (dy - vy);
            }
        e[s] = fmin(still, moving);
    }
}

enum { LINK_SAME, LINK_SWAP, LINK_NONE };

/* The link from frame b to frame i told by the foot that stood still
 * between them (LIMB_STILL): for each labelling, the least a foot moved
 * (mean of its ankle, heel and toe, body heights); LINK_NONE where
 * neither labelling has a foot clearly still. */
static int limb_still_link(const clip *c, int b, int i, double body_px)
{
    double least[2];
    for (int s = 0; s < 2; s++) {
        least[s] = 1e300;
        for (int side = 0; side < 2; side++) {
            double d = 0;
            for (int p = 13; p < 16; p++) { /* ankles, heels, toes */
                const float *x = c->px[b * N33 + swap_pairs[p][side]], *y = c->px[i * N33 + swap_pairs[p][s ? 1 - side : side]];
                d += hypot(y[0] - x[0], y[1] - x[1]) / 3;
            }
            least[s] = fmin(least[s], d / body_px);
        }
    }
    for (int s = 0; s < 2; s++)
        if (least[s] < LIMB_STILL && least[s] < LIMB_STILL_RATIO * least[1 - s]) return s ? LINK_SWAP : LINK_SAME;
    return LINK_NONE;
}

/* Frame i's legs relabelled. Where its hips face the way its shoulders do
 * (their left-to-right lines within 90 degrees), the hips were right and
 * the legs alone were exchanged (which foot is forward, seen from the
 * side): the legs swap and each one's world points are reflected across
 * the pelvis's middle onto its own hip's side (its picture points only
 * swap). Where they face apart, BlazePose took the hips with the legs:
 * both swap. */
static void swap_legs(clip *c, int i)
{
    v3 *P = &c->P[i * N33], hl = P[KIRE_LM_LEFT_HIP], hr = P[KIRE_LM_RIGHT_HIP];
    if (dot(sub(hl, hr), sub(P[KIRE_LM_LEFT_SHOULDER], P[KIRE_LM_RIGHT_SHOULDER])) <= 0) {
        swap_labels(c, i, 3);
        return;
    }
    swap_labels(c, i, 1);
    v3 m = mid(hl, hr), u = unit(sub(hl, hr));
    for (int k = KIRE_LM_LEFT_KNEE; k <= KIRE_LM_RIGHT_FOOT_INDEX; k++) {
        v3 q = sub(P[k], m);
        P[k] = add(m, sub(q, mul(u, 2 * dot(q, u))));
    }
}

/* Stage 2b. BlazePose swaps the legs for a stretch of frames, at once or
 * where it loses them (both labels fall on one foot for a frame or two and
 * come back exchanged), the feet standing where they were. Only the frames
 * where the legs lie apart in the picture (limbs_apart) can tell: each is
 * linked to the one before it (within LIMB_LINK_S, in one shot) as
 * labelled the same way, or swapped, where one costs LIMB_SWAP_RATIO of
 * the other or less (limb_miss), or where a foot stood still under one
 * labelling only (limb_still_link: the walk from the side, whose feet
 * BlazePose loses as one passes the other); otherwise not linked. Along a chain of
 * links the labels are known but for one choice: the labelling that holds
 * on at least three quarters of a chain spanning LIMB_CHAIN_S or more is
 * taken (the labels are right most of the time, but not always: on the
 * mocap dance at 35 degrees BlazePose has them wrong on 19 of 43 linked
 * frames), and a chain too short or too evenly split is left as it is; a
 * doubtful link ends its chain, so no mistake reaches past it. Frames
 * between two relabelled linked ones are relabelled too. BlazePose's world
 * landmarks keep the legs on their hips' sides even when it swaps them, so
 * legs exchanged alone would cross (on the mocap dance from the front 14
 * frames with the knees and ankles 10 cm or more past each other along the
 * pelvis; 0 in the truth): swap_legs reflects them onto their own sides,
 * or swaps the hips with them where those face against the shoulders
 * (swapped with the legs everywhere, the hips turned half round against
 * the chest for 3-13 frames on the kick and the dance). Returns the frames
 * relabelled. */
static int relabel_legs(clip *c, double body_px)
{
    int n = c->n, gap = (int)lround(LIMB_LINK_S * c->fps), m = 0, relabelled = 0;
    int *at = malloc((size_t)n * sizeof *at);
    uint8_t *link = malloc((size_t)n * 2), *flip = link ? link + n : NULL;
    if (!at || !link) return free(at), free(link), 0;
    for (int i = 0; i < n; i++)
        if (c->present[i] && limbs_apart(c, 1, i, body_px)) at[m++] = i;
    for (int k = 0; k < m; k++) {
        int b = k ? at[k - 1] : -1, i = at[k], linked = b >= 0 && i - b <= (gap > 1 ? gap : 1);
        for (int j = b + 1; linked && j <= i; j++) linked = !c->cut[j];
        link[k] = LINK_NONE;
        if (!linked) continue;
        int a = k >= 2 && at[k - 2] == b - 1 && link[k - 1] == LINK_SAME ? b - 1 : -1;
        double e[2];
        limb_miss(c, 1, a, b, i, e);
        link[k] = e[1] < LIMB_SWAP_RATIO * e[0] ? LINK_SWAP : e[0] < LIMB_SWAP_RATIO * e[1] ? LINK_SAME : LINK_NONE;
        if (link[k] == LINK_NONE) link[k] = (uint8_t)limb_still_link(c, b, i, body_px);
    }
    for (int k = 0, j; k < m; k = j) { /* a chain: at[k..j) */
        int swapped = 0;
        flip[k] = 0;
        for (j = k + 1; j < m && link[j] != LINK_NONE; j++) flip[j] = flip[j - 1] ^ (link[j] == LINK_SWAP), swapped += flip[j];
        int n_chain = j - k, sure = at[j - 1] - at[k] + 1 >= LIMB_CHAIN_S * c->fps;
        int as_first = sure && 4 * swapped <= n_chain, against_first = sure && 4 * swapped >= 3 * n_chain;
        for (int t = k; t < j; t++) flip[t] = as_first ? flip[t] : against_first ? !flip[t] : 0;
    }
    for (int k = 0; k < m; k++) {
        if (!flip[k]) continue;
        int end = k + 1 < m && flip[k + 1] && link[k + 1] != LINK_NONE ? at[k + 1] : at[k] + 1;
        for (int i = at[k]; i < end; i++)
            if (c->present[i]) swap_legs(c, i), relabelled++;
    }
    free(at), free(link);
    return relabelled;
}

/* Stage 2. A frame whose labels disagree with the frames around it (the
 * median of 0.2 s either side) and agree once swapped is swapped back:
 * the whole body first (a front/back flip), then legs, then arms. Runs of
 * swapped frames shorter than the window are caught; returns the frames
 * repaired. */
static int repair_swaps(clip *c, double *buf)
{
    int h = (int)lround(0.2 * c->fps), repaired = 0;
    if (h < 2) h = 2;
    uint8_t *fix = malloc((size_t)c->n);
    v3 ref[32];
    if (!fix) return 0;
    for (int g = 2; g >= 0; g--) {
        int np = 2 * (limb_group[g][1] - limb_group[g][0]);
        for (int i = 0; i < c->n; i++) {
            fix[i] = 0;
            if (!c->present[i]) continue;
            group_reference(c, i, h, g, ref, buf);
            double keep = group_cost(c, i, ref, g, 0), swp = group_cost(c, i, ref, g, 1);
            fix[i] = swp < 0.25 * keep && keep > np * 0.05 * 0.05;
        }
        for (int i = 0; i < c->n; i++)
            if (fix[i]) swap_labels(c, i, g), repaired++;
    }
    free(fix);
    return repaired;
}

/* Stage 2b (camera axes). A camera tilted down or rolled tilts the whole
 * body in its axes, and BlazePose's legs lean back a little besides. Over
 * a clip a person stands upright on average, so the mean direction from the
 * ankles to the shoulders is taken for the world's up as the camera sees it
 * (at most 30 degrees off the camera's): the clip is turned about the
 * camera's centre to put it vertical, which keeps the picture the skeleton
 * makes; the floor's slope (level_floor) then tells the body's own lean
 * from the camera's tilt. Returns that up (unit, camera axes). */
static v3 upright_axis(const clip *c)
{
    v3 u = V(0, 0, 0), up = V(0, -1, 0); /* camera axes: y down */
    for (int i = 0; i < c->n; i++) {
        if (!c->present[i]) continue;
        const v3 *P = &c->P[i * N33];
        double w = fmin(fmin(c->vis[i * N33 + KIRE_LM_LEFT_ANKLE], c->vis[i * N33 + KIRE_LM_RIGHT_ANKLE]), fmin(c->vis[i * N33 + KIRE_LM_LEFT_SHOULDER], c->vis[i * N33 + KIRE_LM_RIGHT_SHOULDER]));
        u = add(u, mul(unit(sub(mid(P[KIRE_LM_LEFT_SHOULDER], P[KIRE_LM_RIGHT_SHOULDER]), mid(P[KIRE_LM_LEFT_ANKLE], P[KIRE_LM_RIGHT_ANKLE]))), w));
    }
    if (len(u) == 0) return up;
    u = unit(u);
    double ang = acos(fmax(-1, fmin(1, dot(u, up)))), cap = 30 * M_PI / 180;
    if (ang > cap) { /* at most the cap: u moved onto the cap's cone around up */
        v3 side = unit(sub(u, mul(up, dot(u, up))));
        u = add(mul(up, cos(cap)), mul(side, sin(cap)));
    }
    return u;
}

/* The rotation matrix taking unit vector u onto unit vector v (the shortest arc). */
static m3 turn_matrix(v3 u, v3 v)
{
    const double a[3] = {u.x, u.y, u.z}, b[3] = {v.x, v.y, v.z};
    float q[4];
    m3 Q;
    kire_quat_arc(a, b, q);
    kire_quat_to_matrix(q, Q.m);
    return Q;
}

/* Stage 2c: each frame's root (camera axes) from its image landmarks
 * against its hip-relative points; w[i] = 1 where solved, else the last
 * solved root is held (w 0). */
static void solve_roots(const clip *c, v3 *root, double *w)
{
    double last[3] = {0, 0, 3};
    float im[N33 * 5];
    for (int i = 0; i < c->n; i++) {
        double R[3];
        w[i] = 0;
        if (c->present[i]) {
            for (int k = 0; k < N33; k++) {
                im[k * 5] = c->px[i * N33 + k][0], im[k * 5 + 1] = c->px[i * N33 + k][1];
                im[k * 5 + 2] = 0, im[k * 5 + 3] = c->vis[i * N33 + k], im[k * 5 + 4] = 1;
            }
            if (kire_fit_solve_root(im, &c->P[i * N33], c->focal, c->cx, c->cy, R)) memcpy(last, R, sizeof last), w[i] = 1;
        }
        root[i] = V(last[0], last[1], last[2]);
    }
}

/* Stage 3 (camera axes): each frame's root (w: 1 where solved) smoothed, its
 * depth hard (root_depth_hz, robust to 30 cm), x and y lightly, and added
 * to the frame's hip-relative points. buf holds 13 n doubles. */
static void place_roots(clip *c, const v3 *root, const double *w, const kire_fit_opts *o, double *buf)
{
    int n = c->n;
    double *y[3] = {buf, buf + n, buf + 2 * (size_t)n}, *x[3] = {buf + 3 * (size_t)n, buf + 4 * (size_t)n, buf + 5 * (size_t)n};
    double *lambda = buf + 6 * (size_t)n, *work = buf + 7 * (size_t)n;
    for (int i = 0; i < n; i++) y[0][i] = root[i].x, y[1][i] = root[i].y, y[2][i] = root[i].z;
    for (int d = 0; d < 3; d++) {
        double l = kire_smooth_lambda(d == 2 ? o->root_depth_hz : o->smooth_max_hz, c->fps);
        for (int i = 0; i < n; i++) lambda[i] = l;
        kire_smooth_break_at_cuts(c->cut, c->n, lambda);
        kire_smooth_robust((const double *const *)&y[d], 1, w, lambda, n, d == 2 ? 0.3 : 0.05, 0, 2, &x[d], work);
    }
    for (int i = 0; i < n; i++)
        for (int k = 0; k < N33; k++) c->P[i * N33 + k] = add(c->P[i * N33 + k], V(x[0][i], x[1][i], x[2][i]));
}

/* Frame i's ray through point q's landmark (camera axes, z = 1). */
static v3 ray_of(const clip *c, int i, int q)
{
    return V((c->px[i * N33 + q][0] - c->cx) / c->focal, (c->px[i * N33 + q][1] - c->cy) / c->focal, 1);
}

/* Stage 3b: each point toward the closest point of its image ray (camera axes). */
static void pull_to_rays(clip *c, double weight)
{
    if (weight <= 0) return;
    for (int i = 0; i < c->n; i++) {
        if (!c->present[i]) continue;
        for (int k = 0; k < N33; k++) {
            v3 *p = &c->P[i * N33 + k];
            v3 d = ray_of(c, i, k);
            v3 q = mul(d, dot(*p, d) / dot(d, d));
            double e = len(sub(q, *p));
            double w = weight * c->vis[i * N33 + k] / (1 + (e / 0.08) * (e / 0.08));
            *p = lerp3(*p, q, w);
        }
    }
}

/* The arms' bones, parent to child (upper arms, then forearms), and how many points past the child
 * move with it (an elbow takes its wrist and the hand's points, a wrist its hand's points: every
 * other landmark from child + 2 on). */
static const int arm_bone[4][3] = {{KIRE_LM_LEFT_SHOULDER, KIRE_LM_LEFT_ELBOW, 4}, {KIRE_LM_RIGHT_SHOULDER, KIRE_LM_RIGHT_ELBOW, 4},
                                   {KIRE_LM_LEFT_ELBOW, KIRE_LM_LEFT_WRIST, 3}, {KIRE_LM_RIGHT_ELBOW, KIRE_LM_RIGHT_WRIST, 3}};

/* A bone's depth is taken front or back of its parent over each run of frames at once: staying
 * costs the distance (m) from BlazePose's point, going over the jump from the frame before times
 * FLIP_COST_S x fps. A turn from front to back passes through the picture's plane, where the two
 * depths meet and going over costs the motion alone; BlazePose's depth, its weakest dimension,
 * also flips where the bone points at the camera (the MMD dance from the front: a wrist 64 cm
 * from in front of the body to behind it in two frames while the picture moved 30 px), and where
 * it did so for less than twice that time the bone stays (the hand no longer pops through the
 * body). Jumps sum to the path's length at any frame rate and distances per frame, hence the
 * frame rate. Over the 17 ground-truth clips (means), each frame's nearer depth (until 2026-12-25)
 * / FLIP_COST_S 0.03 / 0.07 / 0.13 / 0.2 / 0.27 / 0.4 / 0.53 s: PA-MPJPE 79.03 / 79.02 / 78.93 /
 * 78.97 / 78.95 / 78.90 / 78.94 / 78.89 mm, acceleration error 8.35 / 8.30 / 8.27 / 8.27 / 8.27 /
 * 8.25 / 8.22 / 8.22 mm/frame^2, jitter 4.34 / 4.25 / 4.19 / 4.17 / 4.16 / 4.12 / 4.08 / 4.09
 * mm/frame^3 and frames with the arms or legs swapped 3 / 1 / 2 / 0 / 0 / 0 / 1 / 1 (all on the
 * mocap dance at 35 degrees); the mocap kick from the front, whose arms swing through the picture's
 * plane fast, 74.9 / 75.2 / 75.5 / 75.6 / 76.1 / 76.0 / 76.1 / 75.9 mm (README, step 3). */
#define FLIP_COST_S 0.2

/* The two depths along frame i's ray of point q at which the bone from p is L long (t[0] <= t[1];
 * both the ray's closest point to p where it passes farther than L). 0 where q is not seen at 0.5
 * or more on frame i (or the person is missing). */
static int bone_depths(const clip *c, int i, int p, int q, double L, double t[2])
{
    if (!c->present[i] || c->vis[i * N33 + q] < 0.5) return 0;
    v3 P = c->P[i * N33 + p], d = ray_of(c, i, q);
    double dd = dot(d, d), dp = dot(d, P), D = dp * dp - dd * (dot(P, P) - L * L);
    t[0] = t[1] = dp / dd;
    if (D >= 0) t[0] = (dp - sqrt(D)) / dd, t[1] = (dp + sqrt(D)) / dd;
    return 1;
}

/* The cheapest way to each of frame i's two depths t[i][s], from frame i - 1's (cost[i - 1]; none
 * at a run's first frame): cost[i][s], and the depth it came from in from[i][s]. */
static void depth_step(const clip *c, int q, int i, int first, double mu, const double (*t)[2], double (*cost)[2],
                       double (*from)[2])
{
    v3 d = ray_of(c, i, q), Q = c->P[i * N33 + q], e = i > first ? ray_of(c, i - 1, q) : d;
    for (int s = 0; s < 2; s++) {
        v3 x = mul(d, t[i][s]);
        double best = i > first ? HUGE_VAL : 0;
        from[i][s] = 0;
        for (int r = 0; i > first && r < 2; r++) {
            double v = cost[i - 1][r] + mu * len(sub(x, mul(e, t[i - 1][r])));
            if (v < best) best = v, from[i][s] = r;
        }
        cost[i][s] = best + len(sub(x, Q));
    }
}

/* Front or back (pick[i]: 0 or 1, the depth t[i][pick[i]]; -1 where q is not seen) for bone p -> q
 * of length L, by runs of frames where q is seen (none across a cut; FLIP_COST_S). t, cost, from: n
 * each. */
static void pick_depths(const clip *c, int p, int q, double L, double (*t)[2], double (*cost)[2], double (*from)[2],
                        double *pick)
{
    double mu = FLIP_COST_S * c->fps;
    for (int a = 0, b; a < c->n; a = b) {
        for (b = a; b < c->n && (b == a || !c->cut[b]) && bone_depths(c, b, p, q, L, t[b]); b++)
            depth_step(c, q, b, a, mu, (const double(*)[2])t, cost, from);
        if (b == a) { pick[b++] = -1; continue; }
        int s = cost[b - 1][0] <= cost[b - 1][1] ? 0 : 1;
        for (int i = b - 1; i >= a; s = (int)from[i][s], i--) pick[i] = s;
    }
}

/* Stage 3c: each elbow and wrist toward the point of its image ray where its bone (from the
 * shoulder, from the elbow) has its median length over the clip: a bone's length and its picture
 * fix its depth up to front or back, chosen over the clip (pick_depths; where the ray passes further
 * from the parent than the bone reaches, its closest point). The picture is sharper than
 * BlazePose's depth; the pull to the rays alone moves a point across its ray, never along it.
 * Visible points only (visibility 0.5 or more), by weight x visibility, the hand's points with them
 * (camera axes). buf holds 7 n doubles. */
static void arms_onto_rays(clip *c, double weight, double *buf)
{
    if (weight <= 0) return;
    int n = c->n;
    double(*t)[2] = (double(*)[2])buf, (*cost)[2] = (double(*)[2])(buf + 2 * (size_t)n);
    double(*from)[2] = (double(*)[2])(buf + 4 * (size_t)n), *pick = buf + 6 * (size_t)n;
    for (int b = 0; b < 4; b++) {
        int p = arm_bone[b][0], q = arm_bone[b][1], m = 0;
        for (int i = 0; i < n; i++)
            if (c->present[i]) buf[m++] = len(sub(c->P[i * N33 + q], c->P[i * N33 + p]));
        if (!m) continue;
        qsort(buf, (size_t)m, sizeof *buf, cmpd);
        double L = buf[m / 2];
        pick_depths(c, p, q, L, t, cost, from, pick);
        for (int i = 0; i < n; i++) {
            if (pick[i] < 0) continue;
            v3 at = mul(ray_of(c, i, q), t[i][(int)pick[i]]);
            v3 delta = mul(sub(at, c->P[i * N33 + q]), weight * c->vis[i * N33 + q]);
            for (int k = 0; k <= arm_bone[b][2]; k++) {
                int j = k ? q + 2 * k : q;
                c->P[i * N33 + j] = add(c->P[i * N33 + j], delta);
            }
        }
    }
}

/* Per-sample lambda from a speed (m/s): cutoff from smooth_min_hz at rest to
 * smooth_max_hz at smooth_speed, then on to fast_hz at twice smooth_speed. */
static void adaptive_lambda(const double *speed, int n, const kire_fit_opts *o, double fast_hz, double fps, double *lambda)
{
    for (int i = 0; i < n; i++) {
        double a = speed[i] / o->smooth_speed, hz = o->smooth_min_hz + fmin(a, 1) * (o->smooth_max_hz - o->smooth_min_hz);
        if (a > 1) hz += fmin(a - 1, 1) * (fast_hz - o->smooth_max_hz);
        lambda[i] = kire_smooth_lambda(hz, fps);
    }
}

/* Speed (m/s) of a 3-D track by central differences. */
static void track_speed(double *const x[3], int n, double fps, double *speed)
{
    for (int i = 0; i < n; i++) {
        int a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i;
        double dx = x[0][b] - x[0][a], dy = x[1][b] - x[1][a], dz = x[2][b] - x[2][a];
        speed[i] = b > a ? sqrt(dx * dx + dy * dy + dz * dz) * fps / (b - a) : 0;
    }
}

/* Smooths a 3-D track (n samples, stride in v3s) in place: a first pass at
 * speed_hz gives the speed, the second uses the adaptive cutoff. */
static void smooth_track(const clip *c, v3 *track, size_t stride, const double *w, const kire_fit_opts *o, double fast_hz,
                         double speed_hz, double *buf)
{
    int n = c->n;
    double fps = c->fps;
    double *y[3] = {buf, buf + n, buf + 2 * (size_t)n}, *x[3] = {buf + 3 * (size_t)n, buf + 4 * (size_t)n, buf + 5 * (size_t)n};
    double *speed = buf + 6 * (size_t)n, *lambda = buf + 7 * (size_t)n, *work = buf + 8 * (size_t)n;
    for (int i = 0; i < n; i++) {
        y[0][i] = track[i * stride].x;
        y[1][i] = track[i * stride].y;
        y[2][i] = track[i * stride].z;
    }
    double l0 = kire_smooth_lambda(speed_hz, fps);
    for (int i = 0; i < n; i++) lambda[i] = l0;
    kire_smooth_break_at_cuts(c->cut, c->n, lambda);
    kire_smooth_robust((const double *const *)y, 3, w, lambda, n, 0.05, 0, 2, x, work);
    track_speed(x, n, fps, speed);
    adaptive_lambda(speed, n, o, fast_hz, fps, lambda);
    kire_smooth_break_at_cuts(c->cut, c->n, lambda);
    kire_smooth_robust((const double *const *)y, 3, w, lambda, n, 0.05, o->accel_knee / (fps * fps), 3, x, work);
    for (int i = 0; i < n; i++) track[i * stride] = V(x[0][i], x[1][i], x[2][i]);
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The wrists and shoulders, whose raw tracks the hands' and the face's points are smoothed from. */
static const int anchor_point[4] = {KIRE_LM_LEFT_WRIST, KIRE_LM_RIGHT_WRIST, KIRE_LM_LEFT_SHOULDER, KIRE_LM_RIGHT_SHOULDER};

/* Which anchor point k is smoothed from: 0/1 its wrist, 2 the shoulders' midpoint, -1 the hips. */
static int end_anchor(int k)
{
    if (k >= KIRE_LM_LEFT_PINKY && k <= KIRE_LM_RIGHT_THUMB) return (k - KIRE_LM_LEFT_PINKY) & 1;
    return k <= KIRE_LM_MOUTH_RIGHT ? 2 : -1;
}

/* An anchor's track at frame i: raw[i][4] as it came, or c's smoothed points (hip-relative). */
static v3 anchor_at(const clip *c, const v3 *raw, int i, int a)
{
    if (raw) return a < 2 ? raw[i * 4 + a] : mid(raw[i * 4 + 2], raw[i * 4 + 3]);
    return a < 2 ? c->P[i * N33 + anchor_point[a]] : mid(c->P[i * N33 + KIRE_LM_LEFT_SHOULDER], c->P[i * N33 + KIRE_LM_RIGHT_SHOULDER]);
}

/* v turned about the vertical (Y) by the heading whose cosine and sine are cs[0], cs[1] (sign -1: back). */
static v3 yaw_turn(v3 v, const double cs[2], double sign)
{
    return V(v.x * cs[0] - sign * v.z * cs[1], v.y, sign * v.x * cs[1] + v.z * cs[0]);
}

/* Point k smoothed: relative to the hips (a < 0; c->P[k] left hip-relative), or as an offset from
 * anchor a scaled to END_LEVER_M, added back to the smoothed anchor (already in c->P, hip-relative);
 * with yaw_in, turned back by that heading first and by yaw_out's after (hips_heading's [n][2]). */
static void smooth_point(clip *c, int k, int a, const v3 *hip, const v3 *raw, v3 *rel, double *w, const kire_fit_opts *o,
                         const kire_fit_opts *po, const double (*yaw_in)[2], const double (*yaw_out)[2], double *buf)
{
    int n = c->n, leg = k >= KIRE_LM_LEFT_KNEE, m = 0;
    double scale = 1;
    for (int i = 0; i < n; i++) {
        rel[i] = sub(c->P[i * N33 + k], a < 0 ? hip[i] : anchor_at(c, raw, i, a));
        if (yaw_in) rel[i] = yaw_turn(rel[i], yaw_in[i], -1);
        w[i] = c->present[i] ? 0.2 + 0.8 * c->vis[i * N33 + k] : 0;
    }
    if (a >= 0) { /* the offset's median length to the lever */
        double *l = buf;
        for (int i = 0; i < n; i++)
            if (c->present[i]) l[m++] = len(rel[i]);
        qsort(l, (size_t)m, sizeof *l, cmpd);
        scale = m && l[m / 2] > 1e-3 ? END_LEVER_M / l[m / 2] : 1;
        for (int i = 0; i < n; i++) rel[i] = mul(rel[i], scale);
    }
    double speed_hz = 0.5 * (leg ? LEG_SPEED_SHARE : 1) * o->smooth_max_hz;
    smooth_track(c, rel, 1, w, po, FAST_HZ_SHARE * o->smooth_max_hz, speed_hz, buf);
    for (int i = 0; yaw_out && i < n; i++) rel[i] = yaw_turn(rel[i], yaw_out[i], 1);
    for (int i = 0; i < n; i++) c->P[i * N33 + k] = a < 0 ? rel[i] : add(mul(rel[i], 1 / scale), anchor_at(c, NULL, i, a));
}

/* The heading of each frame's hips' line (left minus right hip, in the floor's plane): cosine, sine. */
static void hips_heading(const clip *c, double (*cs)[2])
{
    for (int i = 0; i < c->n; i++) {
        v3 h = sub(c->P[i * N33 + KIRE_LM_LEFT_HIP], c->P[i * N33 + KIRE_LM_RIGHT_HIP]);
        double l = hypot(h.x, h.z);
        cs[i][0] = l > 1e-9 ? h.x / l : 1, cs[i][1] = l > 1e-9 ? h.z / l : 0;
    }
}

/* Stage 4 (world axes): root = hip midpoint, smoothed; points relative to it, smoothed (the legs' and
 * the shoulders' cutoff at LEG_MAX_SHARE of the others'), the hands' and the face's relative to their
 * anchors. */
static void smooth_clip(clip *c, const kire_fit_opts *o, double *buf)
{
    int n = c->n;
    v3 *root = malloc((size_t)n * sizeof *root), *rel = malloc((size_t)n * sizeof *rel), *hip = malloc((size_t)n * sizeof *hip);
    v3 *anchor = malloc((size_t)n * 4 * sizeof *anchor);
    double(*heading)[2] = malloc((size_t)n * 2 * sizeof *heading);
    double *w = buf + 14 * (size_t)n;
    if (!root || !rel || !hip || !anchor || !heading) goto done;
    for (int i = 0; i < n; i++) hip[i] = root[i] = mid(c->P[i * N33 + KIRE_LM_LEFT_HIP], c->P[i * N33 + KIRE_LM_RIGHT_HIP]);
    for (int i = 0; i < n; i++) w[i] = c->present[i] ? 1 : 0;
    kire_fit_opts ro = *o; /* the body's centre moves smoothly: at most 3 Hz, however fast */
    ro.smooth_max_hz = fmin(o->smooth_max_hz, ROOT_MAX_HZ);
    ro.smooth_min_hz = fmin(o->smooth_min_hz, ro.smooth_max_hz);
    smooth_track(c, root, 1, w, &ro, ro.smooth_max_hz, 0.5 * ro.smooth_max_hz, buf);
    kire_fit_opts lo = *o;
    lo.smooth_max_hz = LEG_MAX_SHARE * o->smooth_max_hz;
    lo.smooth_min_hz = fmin(o->smooth_min_hz, lo.smooth_max_hz);
    for (int i = 0; i < n; i++) /* the anchors as they came: wrists, shoulders */
        for (int a = 0; a < 4; a++) anchor[i * 4 + a] = c->P[i * N33 + anchor_point[a]];
    hips_heading(c, heading);
    for (int k = 0; k < N33; k++) /* the body's points but the shoulders, then they, then the hands' and the face's */
        if (end_anchor(k) < 0 && !is_shoulder(k))
            smooth_point(c, k, -1, hip, anchor, rel, w, o, k >= KIRE_LM_LEFT_KNEE ? &lo : o, NULL, NULL, buf);
    hips_heading(c, heading + n);
    smooth_point(c, KIRE_LM_LEFT_SHOULDER, -1, hip, anchor, rel, w, o, &lo, heading, heading + n, buf);
    smooth_point(c, KIRE_LM_RIGHT_SHOULDER, -1, hip, anchor, rel, w, o, &lo, heading, heading + n, buf);
    for (int k = 0; k < N33; k++)
        if (end_anchor(k) >= 0) smooth_point(c, k, end_anchor(k), hip, anchor, rel, w, o, o, NULL, NULL, buf);
    for (int i = 0; i < n; i++)
        for (int k = 0; k < N33; k++) c->P[i * N33 + k] = add(c->P[i * N33 + k], root[i]);
done:
    free(root);
    free(rel);
    free(hip);
    free(anchor);
    free(heading);
}

/* A low percentile of each frame's lowest of two points (Y), over frames from..to-1. */
static double low_percentile(const clip *c, int from, int to, int a, int b, double *buf)
{
    int m = 0;
    for (int i = from; i < to; i++)
        if (c->present[i]) buf[m++] = fmin(c->P[i * N33 + a].y, c->P[i * N33 + b].y);
    if (!m) return 0;
    qsort(buf, (size_t)m, sizeof *buf, cmpd);
    return buf[(m * 15) / 100];
}

/* The floor's height (Y) under the heels of frames from..to-1. */
static double floor_height(const clip *c, int from, int to, double *buf)
{
    return low_percentile(c, from, to, KIRE_LM_LEFT_HEEL, KIRE_LM_RIGHT_HEEL, buf) - KIRE_HEEL_ABOVE_SOLE;
}

/* The floor (Y) under the heels. BlazePose puts the toe tips of a flat,
 * planted foot several centimetres below the heels; the toes are raised by
 * that clip-wide offset (at most 10 cm) so a planted foot lies flat. */
static double find_floor(clip *c, double *buf)
{
    double heel = low_percentile(c, 0, c->n, KIRE_LM_LEFT_HEEL, KIRE_LM_RIGHT_HEEL, buf);
    double toe = low_percentile(c, 0, c->n, KIRE_LM_LEFT_FOOT_INDEX, KIRE_LM_RIGHT_FOOT_INDEX, buf);
    double lift = fmin(fmax(heel - toe, 0), 0.10);
    for (int i = 0; i < c->n; i++) {
        c->P[i * N33 + KIRE_LM_LEFT_FOOT_INDEX].y += lift;
        c->P[i * N33 + KIRE_LM_RIGHT_FOOT_INDEX].y += lift;
    }
    return heel - KIRE_HEEL_ABOVE_SOLE;
}

/* The frame after the last of the shot that starts at frame a: the next cut, or n. */
static int shot_end(const clip *c, int a)
{
    int b = a + 1;
    while (b < c->n && !c->cut[b]) b++;
    return b;
}

/* Each frame's shot's floor (floor_height over the shot) less the first shot's, in h[n]: 0 for a
 * shot with less than SHOT_FLOOR_S of the person, and for the shots after the KIRE_FIT_CUTS_LISTED-th
 * cut the last listed one's (their camera is that one's: kire_fit_camera_at). Returns the first
 * shot's floor (the clip's, where the first shot is short). */
static double shot_floors(const clip *c, double *h, double *buf)
{
    double first = floor_height(c, 0, c->n, buf), y = 0;
    for (int a = 0, s = 0; a < c->n; s++) {
        int b = shot_end(c, a), m = 0;
        for (int i = a; i < b; i++) m += c->present[i] != 0;
        if (s <= KIRE_FIT_CUTS_LISTED) y = m >= SHOT_FLOOR_S * c->fps ? floor_height(c, a, b, buf) : NAN;
        if (s == 0 && !isnan(y)) first = y;
        for (int i = a; i < b; i++) h[i] = y;
        a = b;
    }
    for (int i = 0; i < c->n; i++) h[i] = isnan(h[i]) ? 0 : h[i] - first;
    return first;
}

/* Stage 5a: every shot on its own floor at Y = 0 (shot_floors; the points, the camera with the first
 * shot's, c->shift with the others'); returns how far the first shot went down (m). */
static double shots_on_floor(clip *c, double *h, double *buf)
{
    double dy = shot_floors(c, h, buf);
    for (int i = 0; i < c->n; i++) {
        for (int k = 0; k < N33; k++) c->P[i * N33 + k].y -= dy + h[i];
        if (c->shift) c->shift[i].y -= h[i];
    }
    c->cam.y -= dy;
    return dy;
}

/* p turned about the vertical (Y) by th radians: the heading of shot_heading grows by th. */
static v3 turn_y(v3 p, double th) { return V(cos(th) * p.x + sin(th) * p.z, p.y, -sin(th) * p.x + cos(th) * p.z); }

/* The heading (radians about Y) of the body's left-to-right line (hips' and shoulders' together, over
 * the floor) over up to SHOT_HEADING_FRAMES frames with the person from frame i going dir (-1, 1)
 * within frames lo..hi-1. */
static double shot_heading(const clip *c, int i, int dir, int lo, int hi)
{
    v3 s = V(0, 0, 0);
    for (int f = i, m = 0; f >= lo && f < hi && m < SHOT_HEADING_FRAMES; f += dir) {
        if (!c->present[f]) continue;
        const v3 *P = &c->P[(size_t)f * N33];
        s = add(s, add(unit(sub(P[KIRE_LM_LEFT_HIP], P[KIRE_LM_RIGHT_HIP])), unit(sub(P[KIRE_LM_LEFT_SHOULDER], P[KIRE_LM_RIGHT_SHOULDER]))));
        m++;
    }
    return atan2(-s.z, s.x);
}

/* Frames a..b-1 (one shot) turned by th about the vertical, then moved by t (world). */
static void move_shot(clip *c, int a, int b, double th, v3 t)
{
    for (int i = a; i < b; i++) {
        for (int k = 0; k < N33; k++) c->P[i * N33 + k] = add(turn_y(c->P[i * N33 + k], th), t);
        c->shift[i] = add(turn_y(c->shift[i], th), t);
        c->turn[i] += th;
    }
}

/* Stage 5c: each shot turned and moved over the floor to go on from where the shot before it left
 * off — its hips at the cut where the last frame with the person before it had them, the body facing
 * as it faced there — so the character neither leaps nor spins at a cut: either side of a cut was
 * seen by another camera, or is someone else. The shots after the KIRE_FIT_CUTS_LISTED-th cut move
 * with it. */
static void shots_go_on(clip *c)
{
    for (int a = 1, s = 1; a < c->n; a++) {
        if (!c->cut[a]) continue;
        int prev = a - 1, b = shot_end(c, a);
        while (prev > 0 && !c->present[prev]) prev--;
        double th = remainder(shot_heading(c, prev, -1, 0, a) - shot_heading(c, a, 1, a, b), 2 * M_PI);
        v3 from = mid(c->P[a * N33 + KIRE_LM_LEFT_HIP], c->P[a * N33 + KIRE_LM_RIGHT_HIP]);
        v3 t = sub(mid(c->P[prev * N33 + KIRE_LM_LEFT_HIP], c->P[prev * N33 + KIRE_LM_RIGHT_HIP]), turn_y(from, th));
        if (s++ > KIRE_FIT_CUTS_LISTED) th = c->turn[prev] - c->turn[a], t = sub(c->shift[prev], turn_y(c->shift[a], th));
        t.y = 0;
        move_shot(c, a, b, th, t);
    }
}

/* The camera's centre for frame i (world): the clip's, turned and moved with the frame's shot. */
static v3 camera_of(const clip *c, int i) { return c->shift ? add(turn_y(c->cam, c->turn[i]), c->shift[i]) : c->cam; }

/* Speed of point k in the image, in body heights per second: a planted
 * foot stands still in the picture whatever the depth estimate says.
 * Pixels averaged over 5 frames first; body height from the torso (px). */
static void image_speed(const clip *c, int k, double body_px, double *v)
{
    for (int i = 0; i < c->n; i++) {
        double p[2][2] = {{0, 0}, {0, 0}};
        int m[2] = {0, 0};
        for (int e = 0; e < 2; e++) {
            int centre = e ? i + 1 : i - 1;
            for (int j = centre - 2; j <= centre + 2; j++) {
                if (j < 0 || j >= c->n || !c->present[j]) continue;
                p[e][0] += c->px[j * N33 + k][0], p[e][1] += c->px[j * N33 + k][1], m[e]++;
            }
        }
        v[i] = m[0] && m[1] ? hypot(p[1][0] / m[1] - p[0][0] / m[0], p[1][1] / m[1] - p[0][1] / m[0]) * c->fps / 2 / body_px : 1e9;
    }
}

/* The person's height in pixels: 3.3 torso lengths (median over the clip). */
static double body_pixels(const clip *c, double *buf)
{
    int m = 0;
    for (int i = 0; i < c->n; i++) {
        if (!c->present[i]) continue;
        const float *ls = c->px[i * N33 + KIRE_LM_LEFT_SHOULDER], *rs = c->px[i * N33 + KIRE_LM_RIGHT_SHOULDER], *lh = c->px[i * N33 + KIRE_LM_LEFT_HIP], *rh = c->px[i * N33 + KIRE_LM_RIGHT_HIP];
        buf[m++] = hypot(0.5 * (ls[0] + rs[0] - lh[0] - rh[0]), 0.5 * (ls[1] + rs[1] - lh[1] - rh[1]));
    }
    if (!m) return 100;
    qsort(buf, (size_t)m, sizeof *buf, cmpd);
    return fmax(3.3 * buf[m / 2], 10);
}

/* A point's image speed for telling a swing (body heights a second): the
 * lowest over this frame and the next two, so a foot that is landing (about
 * to stand still) is not taken for one swinging. */
static double swing_speed(const double *vimg, int n, int i)
{
    double v = vimg[i];
    for (int j = i + 1; j <= i + 2 && j < n; j++) v = fmin(v, vimg[j]);
    return v;
}

/* Contact of one point (heel or toe) per frame, with hysteresis: low
 * (height over the floor) and still (in the world, or in the picture);
 * runs shorter than 0.1 s dropped. vimg: the point's image speed (body
 * heights per second); other: the other foot's, its stiller point's. A
 * point moving in the picture SWING_RATIO times faster than the other foot
 * (and faster than SWING_ON, or SWING_OFF once planted) is swinging,
 * however slowly: a foot swung toward the camera barely moves in the
 * picture and BlazePose's depth barely sees the stride, but the planted
 * foot stands stiller. Gaps between runs under CONTACT_GAP_S are closed
 * (kire_fit_close_contact_gaps); no run crosses a cut. */
static void detect_contact(const clip *c, int k, double floor_y, const double *vimg, const double *other, uint8_t *on)
{
    /* Heights in m over the floor, world speeds in m/s, image speeds in body heights per second;
     * monocular heights and depths are rough, so height only gates and either stillness counts. */
    const double h_on = 0.12, h_off = CONTACT_H_OFF, v_on = 0.6, v_off = 1.2, vi_on = 0.5, vi_off = 0.9, min_run = 0.1;
    int state = 0;
    for (int i = 0; i < c->n; i++) {
        int a = i > 0 ? i - 1 : i, b = i + 1 < c->n ? i + 1 : i;
        v3 d = sub(c->P[b * N33 + k], c->P[a * N33 + k]), p = c->P[i * N33 + k];
        double v = b > a ? hypot(d.x, d.z) * c->fps / (b - a) : 0, h = p.y - floor_y;
        double vs = swing_speed(vimg, c->n, i);
        int faster = vs > SWING_RATIO * other[i];
        if (c->cut[i]) state = 0; /* a new shot: a new footprint */
        if (state) state = !(h > h_off || (v > v_off && (vimg[i] > vi_off || (faster && vs > SWING_OFF))));
        else state = h < h_on && (v < v_on || (vimg[i] < vi_on && !(faster && vs > SWING_ON)));
        on[i] = (uint8_t)state;
    }
    kire_fit_close_contact_gaps(on, c->n, c->fps);
    for (int i = 1; i < c->n; i++)
        if (c->cut[i]) on[i - 1] = 0;
    for (int i = 0; i < c->n;) {
        if (!on[i]) { i++; continue; }
        int j = i;
        while (j < c->n && on[j]) j++;
        if ((j - i) < min_run * c->fps) memset(on + i, 0, (size_t)(j - i));
        i = j;
    }
}

/* The mean place (world) of point k over on[a..b). */
static v3 run_mean(const clip *c, int k, const uint8_t *on, int a, int b)
{
    v3 s = V(0, 0, 0);
    int m = 0;
    for (int i = a; i < b; i++)
        if (on[i] != CONTACT_HELD) s = add(s, c->P[i * N33 + k]), m++;
    return m ? mul(s, 1.0 / m) : c->P[a * N33 + k];
}

/* Point k's image speed from frame i - 1 to i as it came (body heights per second; body_px: pixels),
 * or HUGE_VAL where either frame is missing or i starts a shot. */
static double px_step(const clip *c, int k, int i, double body_px)
{
    if (i < 1 || i >= c->n || !c->present[i] || !c->present[i - 1] || c->cut[i]) return HUGE_VAL;
    const float *a = c->px[(i - 1) * N33 + k], *b = c->px[i * N33 + k];
    return hypot(b[0] - a[0], b[1] - a[1]) * c->fps / body_px;
}

/* Whether point k may be planted on frame f ahead of its run (land_on_time): seen, low, and none of
 * its runs within `keep` frames before it. */
static int may_land(const clip *c, int k, const uint8_t *on, int f, int keep)
{
    if (f < 0 || c->vis[f * N33 + k] < SPIKE_SEEN || c->P[f * N33 + k].y > CONTACT_H_OFF) return 0;
    for (int g = f - keep; g < f; g++)
        if (g >= 0 && on[g]) return 0;
    return 1;
}

/* Each of point k's contact runs starts back where the point stopped in the picture (LAND_BACK_S;
 * world axes, floor at 0; body_px: pixels), but for a run space_footprints made take hold later
 * (spaced: its runs before it did; the footprints lie too far apart for the frames between). */
static void land_on_time(const clip *c, int k, double body_px, const uint8_t *spaced, uint8_t *on)
{
    int most = (int)lround(LAND_BACK_S * c->fps), keep = (int)lround(0.1 * c->fps);
    for (int i = 1; i < c->n; i++) {
        if (!on[i] || on[i - 1] || spaced[i - 1]) continue;
        for (int f = i; f > i - most && px_step(c, k, f, body_px) < LAND_STILL && may_land(c, k, on, f - 1, keep); f--)
            on[f - 1] = 1;
    }
}

/* Footprints far apart need the time to go from one to the next: where two
 * of point k's contact runs (in one shot) lie farther apart over the floor
 * than SWING_MPS covers in the frames between them, and the point moved in
 * the picture between them (SWING_PICTURE; else the distance is BlazePose's
 * depth drifting, not a step), the runs let go earlier and take hold
 * later, by half the frames short each (keeping a frame of each): a foot
 * BlazePose saw standing through most of its swing (toward the camera, the
 * walk from the front: 3 frames between footprints 0.8 m apart, and the
 * foot leapt 0.57 m in a frame) does not leap from one to the next. */
static void space_footprints(const clip *c, int k, double body_px, uint8_t *on)
{
    double swing = SWING_MPS / c->fps; /* m a frame */
    for (int a = 0; a < c->n;) {
        if (!on[a]) { a++; continue; }
        int b = a, d, e;
        while (b < c->n && on[b]) b++;
        for (d = b; d < c->n && !on[d]; d++) ;
        if (d >= c->n) break;
        for (e = d; e < c->n && on[e]; e++) ;
        int cut = 0;
        for (int i = b; i <= d; i++) cut |= c->cut[i];
        v3 u = sub(run_mean(c, k, on, d, e), run_mean(c, k, on, a, b));
        const float *x = c->px[(b - 1) * N33 + k], *y = c->px[d * N33 + k];
        int moved = hypot(y[0] - x[0], y[1] - x[1]) > SWING_PICTURE * body_px;
        int need = moved ? (int)ceil(hypot(u.x, u.z) / swing) - (d - b) : 0;
        if (!cut && need > 0) {
            int before = (need + 1) / 2, after = need / 2;
            if (before > b - a - 1) before = b - a - 1;
            if (after > e - d - 1) after = e - d - 1;
            memset(on + b - before, 0, (size_t)before), memset(on + d, 0, (size_t)after);
            d += after;
        }
        a = d;
    }
}

/* A point of the foot on `side` is seen at under HOLD_SEEN on frame i or one of the next two. */
static int unseen_soon(const clip *c, int i, int side)
{
    for (int j = i; j <= i + 2 && j < c->n; j++)
        for (int p = 0; p < 3; p++)
            if (c->present[j] && c->vis[j * N33 + foot_points[side][p]] < HOLD_SEEN) return 1;
    return 0;
}

/* hold_unseen's test on frame i: the foot on `side` unseen soon while the other foot's heel and toe
 * (other_heel, other_toe: their contacts) are both off the floor, within one shot. */
static int unseen_while_off(const clip *c, int i, int side, const uint8_t *other_heel, const uint8_t *other_toe)
{
    return !c->cut[i] && c->present[i] && !other_heel[i] && !other_toe[i] && unseen_soon(c, i, side);
}

/* Length (m) from hip to point k through knee and ankle: the median over the clip. */
static double leg_reach(const clip *c, int side, int k, double *buf)
{
    int hip = side ? KIRE_LM_RIGHT_HIP : KIRE_LM_LEFT_HIP, knee = side ? KIRE_LM_RIGHT_KNEE : KIRE_LM_LEFT_KNEE,
        ank = side ? KIRE_LM_RIGHT_ANKLE : KIRE_LM_LEFT_ANKLE, m = 0;
    for (int i = 0; i < c->n; i++) {
        if (!c->present[i]) continue;
        const v3 *q = c->P + (size_t)i * N33;
        buf[m++] = len(sub(q[hip], q[knee])) + len(sub(q[knee], q[ank])) + len(sub(q[ank], q[k]));
    }
    if (!m) return 1;
    qsort(buf, (size_t)m, sizeof *buf, cmpd);
    return buf[m / 2];
}

/* A planted point that BlazePose does not see (visibility under HOLD_SEEN on the frame or one of the
 * next two) while the other foot is off the floor (no one stands on neither) stays planted: in its
 * run it is not let go as its landmark rises, and it is not left out of the footprint; where its run
 * ends it is held on while that lasts and its footprint lies within the leg's reach of its hip, for
 * up to HOLD_MAX_S (CONTACT_HELD). An unseen landmark is a guess, and behind the other leg it drifts
 * with it (the salsa from the front: the standing foot 45 px up and across with the stepping one). */
static void hold_unseen(const clip *c, const int point[4], uint8_t *on, double *buf)
{
    int n = c->n, most = (int)lround(HOLD_MAX_S * c->fps);
    for (int p = 0; p < 4; p++) {
        int side = p / 2, k = point[p], hip = side ? KIRE_LM_RIGHT_HIP : KIRE_LM_LEFT_HIP;
        const uint8_t *oh = on + 2 * (1 - side) * n, *ot = oh + n;
        uint8_t *o = on + p * n;
        double reach = HOLD_REACH * leg_reach(c, side, k, buf);
        for (int a = 0; a < n;) {
            if (!o[a]) { a++; continue; }
            int b = a;
            while (b < n && o[b]) b++;
            for (int i = a; i < b; i++)
                if (unseen_while_off(c, i, side, oh, ot)) o[i] = CONTACT_UNSEEN;
            v3 foot = run_mean(c, k, o, a, b);
            int i = b;
            while (i < n && i - b < most && unseen_while_off(c, i, side, oh, ot) && (i + 2 >= n || !o[i + 2]) &&
                   len(sub(c->P[i * N33 + hip], foot)) <= reach)
                o[i++] = CONTACT_HELD;
            a = i;
        }
    }
}

/* Mean image place (px) of point k over frames [a, b). */
static void px_mean(const clip *c, int k, int a, int b, double out[2])
{
    out[0] = out[1] = 0;
    for (int i = a; i < b; i++) out[0] += c->px[i * N33 + k][0], out[1] += c->px[i * N33 + k][1];
    out[0] /= (b - a), out[1] /= (b - a);
}

/* Mean distance (px) of point k over [a, b) from place m. */
static double px_spread(const clip *c, int k, int a, int b, const double m[2])
{
    double s = 0;
    for (int i = a; i < b; i++) s += hypot(c->px[i * N33 + k][0] - m[0], c->px[i * N33 + k][1] - m[1]);
    return s / (b - a);
}

/* Whether, on frames [a, b), the foot on `side` is seen (every point at SPIKE_SEEN or more) and lies
 * apart from the other foot in the picture (STEP_APART body heights, ankle to ankle). */
static int step_seen(const clip *c, int side, int a, int b, double body_px)
{
    int ank = foot_points[side][0], other = foot_points[1 - side][0];
    for (int i = a < 0 ? 0 : a; i < b && i < c->n; i++) {
        if (!c->present[i] || c->cut[i]) return 0;
        for (int p = 0; p < 3; p++)
            if (c->vis[i * N33 + foot_points[side][p]] < SPIKE_SEEN) return 0;
        const float *x = c->px[i * N33 + ank], *y = c->px[i * N33 + other];
        if (hypot(x[0] - y[0], x[1] - y[1]) < STEP_APART * body_px) return 0;
    }
    return 1;
}

/* The frames [*lo, *hi) of the run through frame s (on: a point's contacts): up to w either side of s. */
static void step_window(const uint8_t *on, int n, int s, int w, int *lo, int *hi)
{
    *lo = s, *hi = s + 1;
    while (*lo > 0 && *lo > s - w && on[*lo - 1]) (*lo)--;
    while (*hi < n && *hi <= s + w && on[*hi]) (*hi)++;
}

/* How far (body heights) point k steps in the picture at frame s of its run: from its mean place
 * over the window's frames before s to that after (at least m frames each), each place standing
 * still (its spread under STEP_STILL of the distance), STEP_WORLD apart over the floor, the foot
 * seen and apart from the other (step_seen); 0 where it does not step. */
static double step_at(const clip *c, int k, int side, const uint8_t *on, int s, int w, int m, double body_px)
{
    int lo, hi;
    step_window(on, c->n, s, w, &lo, &hi);
    if (s - lo < m || hi - (s + 1) < m) return 0;
    double u[2], v[2];
    px_mean(c, k, lo, s, u), px_mean(c, k, s + 1, hi, v);
    double apart = hypot(u[0] - v[0], u[1] - v[1]);
    if (apart < STEP_PICTURE * body_px || px_spread(c, k, lo, s, u) >= STEP_STILL * apart ||
        px_spread(c, k, s + 1, hi, v) >= STEP_STILL * apart)
        return 0;
    v3 d = sub(run_mean(c, k, on, s + 1, hi), run_mean(c, k, on, lo, s));
    return hypot(d.x, d.z) >= STEP_WORLD && step_seen(c, side, s - 3, s + 3, body_px) ? apart / body_px : 0;
}

/* Point k's run let go at its step at frame s and on the frames about it that lie near neither
 * place (farther than STEP_STILL of the step from both): the foot on its way. */
static void let_go_step(const clip *c, int k, uint8_t *on, int s, int w)
{
    int lo, hi;
    step_window(on, c->n, s, w, &lo, &hi);
    double u[2], v[2];
    px_mean(c, k, lo, s, u), px_mean(c, k, s + 1, hi, v);
    double near = STEP_STILL * hypot(u[0] - v[0], u[1] - v[1]);
    on[s] = 0;
    for (int j = s - 1; j > lo && hypot(c->px[j * N33 + k][0] - u[0], c->px[j * N33 + k][1] - u[1]) > near; j--) on[j] = 0;
    for (int j = s + 1; j < hi - 1 && hypot(c->px[j * N33 + k][0] - v[0], c->px[j * N33 + k][1] - v[1]) > near; j++) on[j] = 0;
}

/* Whether step[s] is taken: a step, the largest within w frames (the first of equals), and the
 * other foot's (other: its heel's or toe's, the larger) no larger anywhere within them. */
static int step_taken(const double *step, const double *other, int n, int s, int w)
{
    if (step[s] <= 0) return 0;
    for (int j = s - w < 0 ? 0 : s - w; j <= s + w && j < n; j++)
        if ((j != s && (step[j] > step[s] || (step[j] == step[s] && j < s))) || other[j] > step[s]) return 0;
    return 1;
}

/* A contact run in which the foot stands in two places is two footprints: a small step that never
 * lifts the foot to the let-go height, a shuffle, a pivot (STEP_WINDOW_S and after). Each point's
 * steps (step_at) are found first; one is taken where it is the largest within the window and the
 * other foot steps less (a foot that moves while the other steps is BlazePose's drag: Kire's
 * figure's planted left foot, 0.05 body heights as the right one stepped 0.08). buf: 6n doubles. */
static void split_steps(const clip *c, const int point[4], double body_px, uint8_t *on, double *buf)
{
    int n = c->n, w = (int)lround(STEP_WINDOW_S * c->fps), m = (int)ceil(STEP_MIN_S * c->fps);
    double *step = buf, *foot = buf + 4 * (size_t)n; /* [4][n] each point's, [2][n] each foot's larger */
    for (int p = 0; p < 4; p++)
        for (int s = 0; s < n; s++)
            step[p * n + s] = on[p * n + s] ? step_at(c, point[p], p / 2, on + p * n, s, w, m, body_px) : 0;
    for (int side = 0; side < 2; side++)
        for (int s = 0; s < n; s++) foot[side * n + s] = fmax(step[2 * side * n + s], step[(2 * side + 1) * n + s]);
    for (int p = 0; p < 4; p++)
        for (int s = 0; s < n; s++)
            if (step_taken(step + p * n, foot + (1 - p / 2) * n, n, s, w)) let_go_step(c, point[p], on + p * n, s, w);
}

void kire_fit_close_contact_gaps(uint8_t *on, int n, double fps)
{
    for (int i = 1; i < n;) {
        if (on[i] || !on[i - 1]) { i++; continue; }
        int j = i;
        while (j < n && !on[j]) j++;
        if (j < n && j - i < CONTACT_GAP_S * fps) memset(on + i, 1, (size_t)(j - i));
        i = j;
    }
}

static double clamp01(double x) { return x < 0 ? 0 : (x > 1 ? 1 : x); }

/* Frames over which a lock eases in or out, from frame `from` (the first
 * let-go frame) going `dir` (-1: back, before a run; +1: on, after it):
 * half the gap to the point's next run that way, at least `ramp` and at
 * most LOCK_EASE_MAX_S (or that where no run follows), and never past a
 * cut. */
static int ease_frames(const clip *c, const uint8_t *on, int from, int dir, int ramp)
{
    int most = (int)lround(LOCK_EASE_MAX_S * c->fps), g = 0, f = from;
    while (f >= 0 && f < c->n && !on[f]) f += dir, g++;
    int len = f >= 0 && f < c->n ? g / 2 : most; /* no run that way: the longest */
    len = len < ramp ? ramp : len > most ? most : len;
    for (int r = 0; r < len; r++) /* not into another shot */
        if (dir > 0 ? from + r < c->n && c->cut[from + r] : from - r + 1 < c->n && from - r + 1 > 0 && c->cut[from - r + 1]) return r;
    return len;
}

/* Correction that locks point k where on[] (anchor: its mean position over
 * each run, on the floor), eased in and out (ease_frames: at least `ramp`
 * frames, up to half the gap to the next run); its strength (0..1)
 * in wt, to be multiplied in. Where two runs' easings meet (a short swing),
 * the frame takes their corrections' mean weighted by the easings, so the
 * foot goes from one footprint to the next without a step (eased, eased_w:
 * n each, work). The lock lets go gradually as the point rises
 * above the run's mean height (from 4 to 10 cm), so a foot that starts to
 * lift is released without a pop. */
static void contact_correction(const clip *c, int k, const uint8_t *on, double floor_y, int ramp, v3 *corr, double *wt,
                               v3 *eased, double *eased_w)
{
    for (int i = 0; i < c->n; i++) corr[i] = eased[i] = V(0, 0, 0), wt[i] = eased_w[i] = 0;
    for (int i = 0; i < c->n;) {
        if (!on[i]) { i++; continue; }
        int j = i;
        while (j < c->n && on[j]) j++;
        v3 anchor = run_mean(c, k, on, i, j);
        double h_run = anchor.y;
        anchor.y = floor_y + KIRE_HEEL_ABOVE_SOLE;
        for (int f = i; f < j; f++) {
            v3 d = sub(anchor, c->P[f * N33 + k]);
            double w = on[f] >= CONTACT_UNSEEN ? 1 : clamp01((0.10 - (c->P[f * N33 + k].y - h_run)) / 0.06);
            corr[f] = d, wt[f] = w;
        }
        for (int e = 0; e < 2; e++) { /* eased in before the run (e = 0) and out after it */
            int len = ease_frames(c, on, e ? j : i - 1, e ? 1 : -1, ramp);
            for (int r = 1; r <= len; r++) {
                double u = 1 - (double)r / (len + 1), w = u * u * (3 - 2 * u) * wt[e ? j - 1 : i];
                int f = e ? j - 1 + r : i - r;
                if (f < 0 || f >= c->n || on[f]) continue;
                eased[f] = add(eased[f], mul(corr[e ? j - 1 : i], w)), eased_w[f] += w;
            }
        }
        i = j;
    }
    for (int f = 0; f < c->n; f++) /* between two runs, their corrections blended by their weights: no step */
        if (!on[f] && eased_w[f] > 0) corr[f] = mul(eased[f], 1 / eased_w[f]), wt[f] = fmin(eased_w[f], 1);
}

/* One foot's corrections from its heel and toe contacts: `back` for the
 * ankle and heel, `front` for the toe; weight = the stronger contact's.
 * tmp: 3n v3s, wtmp: 3n doubles, work. */
static void foot_correction(const clip *c, int side, const uint8_t *on_heel, const uint8_t *on_toe, int ramp, v3 *back,
                            v3 *front, double *weight, v3 *tmp, double *wtmp)
{
    int n = c->n, heel = side ? KIRE_LM_RIGHT_HEEL : KIRE_LM_LEFT_HEEL, toe = side ? KIRE_LM_RIGHT_FOOT_INDEX : KIRE_LM_LEFT_FOOT_INDEX;
    v3 *ch = tmp, *ct = tmp + n;
    double *wh = wtmp, *wt = wtmp + n;
    contact_correction(c, heel, on_heel, 0, ramp, ch, wh, tmp + 2 * n, wtmp + 2 * n);
    contact_correction(c, toe, on_toe, 0, ramp, ct, wt, tmp + 2 * n, wtmp + 2 * n);
    for (int i = 0; i < n; i++) {
        double a = wh[i], b = wt[i], m = fmax(a, b);
        weight[i] = m;
        back[i] = front[i] = V(0, 0, 0);
        if (m <= 0) continue;
        back[i] = mul(add(mul(ch[i], a), mul(ct[i], 0.3 * b)), m / (a + 0.3 * b));
        front[i] = mul(add(mul(ch[i], 0.3 * a), mul(ct[i], b)), m / (0.3 * a + b));
    }
}

/* Moves every point of each frame by r (world). */
static void shift_frames(clip *c, const v3 *r)
{
    for (int i = 0; i < c->n; i++)
        for (int k = 0; k < N33; k++) c->P[i * N33 + k] = add(c->P[i * N33 + k], r[i]);
}

/* The body follows its planted feet: the contact corrections, averaged
 * over the feet in contact and smoothed (1 Hz), move the whole body along
 * the camera's ray through the hips (so it stays where the video shows
 * it, only nearer or farther): the pose relative to the hips is kept and
 * the root's depth takes up the skating. */
static void root_from_contacts(clip *c, const v3 *back, const double *weight, double *buf)
{
    int n = c->n;
    double *y[3] = {buf, buf + n, buf + 2 * (size_t)n}, *x[3] = {buf + 3 * (size_t)n, buf + 4 * (size_t)n, buf + 5 * (size_t)n};
    double *w = buf + 6 * (size_t)n, *lambda = buf + 7 * (size_t)n, *work = buf + 8 * (size_t)n;
    double l = kire_smooth_lambda(FOLLOW_FEET_HZ, c->fps);
    for (int i = 0; i < n; i++) {
        double wl = weight[i], wr = weight[n + i], sw = wl + wr;
        v3 m = sw > 0 ? mul(add(mul(back[i], wl), mul(back[n + i], wr)), 1.0 / sw) : V(0, 0, 0);
        y[0][i] = m.x, y[1][i] = m.y, y[2][i] = m.z;
        w[i] = sw > 0 ? fmax(wl, wr) : 0.01; /* between contacts: bridged, drawn weakly back to no shift */
        lambda[i] = l;
    }
    kire_smooth_break_at_cuts(c->cut, c->n, lambda);
    kire_smooth_robust((const double *const *)y, 3, w, lambda, n, 0, 0, 0, x, work);
    v3 *r = (v3 *)(buf + 13 * (size_t)n); /* 3n doubles */
    for (int i = 0; i < n; i++) {
        v3 ray = unit(sub(mid(c->P[i * N33 + KIRE_LM_LEFT_HIP], c->P[i * N33 + KIRE_LM_RIGHT_HIP]), camera_of(c, i)));
        r[i] = mul(ray, dot(V(x[0][i], x[1][i], x[2][i]), ray));
    }
    shift_frames(c, r);
}

/* Along X (axis 0) or Z (axis 2) of a world point. */
static double along(v3 p, int axis) { return axis ? p.z : p.x; }

/* Weighted least-squares line Y = b u + c through points q[0..m), u their
 * X or Z (axis 0 or 2: the floor's height across the picture or along the
 * depth). */
static int fit_floor_line(const v3 *q, const double *w, int m, int axis, double bc[2])
{
    double sw = 0, sz = 0, sy = 0, szz = 0, szy = 0;
    for (int j = 0; j < m; j++) {
        double u = along(q[j], axis);
        sw += w[j], sz += w[j] * u, sy += w[j] * q[j].y, szz += w[j] * u * u, szy += w[j] * u * q[j].y;
    }
    double det = sw * szz - sz * sz;
    if (sw <= 0 || det < 1e-9 * sw * sw) return 0;
    bc[0] = (sw * szy - sz * sy) / det;
    bc[1] = (sy - bc[0] * sz) / sw;
    return 1;
}

/* Where the feet stood (world): in each half second, the lowest heel of
 * either foot, which is on the floor unless the person is in the air (the
 * floor line's robust weights take those), its height over its shot's
 * floor (c->shot_floor); returns the count. */
static int footprints(const clip *c, v3 *q, double *w, int max)
{
    int m = 0, win = (int)lround(0.5 * c->fps);
    if (win < 2) win = 2;
    for (int i0 = 0; i0 < c->n && m < max; i0 += win) {
        int best = -1;
        double lo = 0;
        for (int i = i0; i < i0 + win && i < c->n; i++) {
            if (!c->present[i]) continue;
            for (int side = 0; side < 2; side++) {
                int k = i * N33 + (side ? KIRE_LM_RIGHT_HEEL : KIRE_LM_LEFT_HEEL);
                double y = c->P[k].y - (c->shot_floor ? c->shot_floor[i] : 0);
                if (best < 0 || y < lo) best = k, lo = y;
            }
        }
        if (best >= 0) q[m] = c->P[best], q[m].y = lo, w[m++] = 1;
    }
    return m;
}

/* The floor's normal once turned by th about X (axis 2: the slope along the depth) or Z (axis 0:
 * across the picture). */
static v3 floor_normal(double th, int axis)
{
    return axis ? V(0, cos(th), -sin(th)) : V(-sin(th), cos(th), 0);
}

/* The camera's pitch (axis 2: its forward axis, row 2 of R H^T) or roll (axis 0: its right axis, row
 * 0) against the level once the world is turned by th as floor_normal (radians, up positive). */
static double camera_tilt(const m3 *R, double th, int axis)
{
    m3 H = turn_matrix(floor_normal(th, axis), V(0, 1, 0)), Ht = mt(&H), Rn = mm(R, &Ht);
    return asin(fmax(-1, fmin(1, Rn.m[axis][1])));
}

/* The floor's slope under the footprints along the depth (axis 2, dY/dZ)
 * or across the picture (axis 0, dY/dX), robust: a footprint off the line
 * by more than 5 cm counts less. Footprints spread over FLOOR_SPREAD_FULL
 * or more that way give the whole slope; over less, it is trusted less, down
 * to none at FLOOR_SPREAD_MIN (a monocular depth wanders by tens of
 * centimetres: no cliff where the spread crosses one value). 0 also where
 * (across) the footprints spread more than half as much along the depth:
 * a diagonal path cannot tell a slope across from one along (or memory is
 * short). */
static int floor_slope(const clip *c, int axis, double *slope)
{
    int max = c->n / (int)fmax(2, lround(0.5 * c->fps)) + 1, ok = 0;
    v3 *q = malloc((size_t)max * sizeof *q);
    double *w = malloc((size_t)max * 2 * sizeof *w), bc[2] = {0, 0}, lo = 1e9, hi = -1e9, zlo = 1e9, zhi = -1e9, trust = 0;
    if (q && w) {
        double *w0 = w + max;
        int m = footprints(c, q, w0, max);
        for (int j = 0; j < m; j++) {
            lo = fmin(lo, along(q[j], axis)), hi = fmax(hi, along(q[j], axis)), w[j] = w0[j];
            zlo = fmin(zlo, q[j].z), zhi = fmax(zhi, q[j].z);
        }
        ok = m >= 4 && hi - lo >= FLOOR_SPREAD_MIN && (axis || zhi - zlo < 0.5 * (hi - lo));
        trust = clamp01((hi - lo - FLOOR_SPREAD_MIN) / (FLOOR_SPREAD_FULL - FLOOR_SPREAD_MIN));
        for (int pass = 0; ok && pass < 3; pass++) {
            ok = fit_floor_line(q, w, m, axis, bc);
            for (int j = 0; ok && j < m; j++) {
                double e = (q[j].y - bc[0] * along(q[j], axis) - bc[1]) / 0.05;
                w[j] = w0[j] / (1 + e * e);
            }
        }
    }
    free(q);
    free(w);
    *slope = bc[0] * trust;
    return ok;
}

/* The turn (radians, as floor_normal) that levels a floor of this slope
 * along axis 2 (pitch) or 0 (roll), as far as it moves the camera toward
 * level: the floor can only give back the part of the upright turn that
 * was the body's lean, so the camera's tilt moves toward level, past it by
 * at most 3 degrees; 0 for no floor a person walks on (over 25 degrees), a
 * turn under half a degree or over 20. */
static double level_turn(const m3 *R, double slope, int axis)
{
    double th = atan(slope), margin = 3 * M_PI / 180;
    if (fabs(th) > 25 * M_PI / 180 || fabs(th) < 1e-6) return 0;
    double p0 = camera_tilt(R, 0, axis), p1 = camera_tilt(R, th, axis), gain = (p1 - p0) / th;
    double p_lo = p0 < 0 ? p0 : -margin, p_hi = p0 > 0 ? p0 : margin, target = fmax(fmin(p1, p_hi), p_lo);
    th = fabs(gain) > 0.5 ? (target - p0) / gain : 0;
    return fabs(th) < 0.5 * M_PI / 180 || fabs(th) > 20 * M_PI / 180 ? 0 : th;
}

/* Stage 4b (world axes). The floor under the footprints: where the person
 * travels a metre or more in depth, the line of their heights along the
 * depth (robust: a footprint off it by more than 5 cm counts less) shows
 * how much of the upright turn was the body's own lean, not the camera's
 * pitch; where they travel across the picture, the line across it shows
 * the same of the camera's roll (BlazePose's legs lean back: a pitch seen
 * from the front, a roll seen from the side). The hips' path is turned
 * about the camera onto the level (each frame's pose kept upright, at most
 * 20 degrees each way) and the camera with it: R = R H^T. Returns the turn
 * given back (degrees, pitch and roll together). */
static double level_floor(clip *c, m3 *R)
{
    double total = 0;
    for (int axis = 2; axis >= 0; axis -= 2) { /* pitch, then roll */
        double slope, th;
        if (!floor_slope(c, axis, &slope) || (th = level_turn(R, slope, axis)) == 0) continue;
        m3 H = turn_matrix(floor_normal(th, axis), V(0, 1, 0)), Ht = mt(&H);
        for (int i = 0; i < c->n; i++) {
            if (!c->present[i]) continue;
            v3 h = sub(mid(c->P[i * N33 + KIRE_LM_LEFT_HIP], c->P[i * N33 + KIRE_LM_RIGHT_HIP]), c->cam);
            v3 d = sub(mv(&H, h), h);
            for (int k = 0; k < N33; k++) c->P[i * N33 + k] = add(c->P[i * N33 + k], d);
        }
        *R = mm(R, &Ht);
        total += fabs(th);
    }
    return total * 180 / M_PI;
}

/* Stage 5b: a foot's lock correction (corr: [2][n], left foot then right;
 * world m) smoothed over time at the legs' cutoff (hz), the planted frames
 * held by weight SETTLE_HOLD (times the lock's strength to the fourth: a
 * lock easing in or out holds little). The foot slows into its footprint
 * and leaves it without the jolt of a correction eased over a few frames;
 * away from the locks the correction stays nought and the motion as it
 * was (a kick keeps its speed). weight: [2][n] the lock's strength; buf
 * holds 14 n doubles. */
static void settle_correction(const clip *c, v3 *corr, const double *weight, double hz, double *buf)
{
    int n = c->n;
    double *y[3] = {buf, buf + n, buf + 2 * (size_t)n}, *x[3] = {buf + 3 * (size_t)n, buf + 4 * (size_t)n, buf + 5 * (size_t)n};
    double *w = buf + 6 * (size_t)n, *lambda = buf + 7 * (size_t)n, *work = buf + 8 * (size_t)n;
    double l = kire_smooth_lambda(hz, c->fps);
    for (int side = 0; side < 2; side++) {
        v3 *d = corr + side * n;
        for (int i = 0; i < n; i++) {
            double h = weight[side * n + i];
            y[0][i] = d[i].x, y[1][i] = d[i].y, y[2][i] = d[i].z;
            w[i] = 1 + SETTLE_HOLD * h * h * h * h;
            lambda[i] = l;
        }
        kire_smooth_break_at_cuts(c->cut, c->n, lambda);
        kire_smooth_robust((const double *const *)y, 3, w, lambda, n, 0, 0, 0, x, work);
        for (int i = 0; i < n; i++) d[i] = V(x[0][i], x[1][i], x[2][i]);
    }
}

/* The floor moved up (the clip and the camera down) to where the planted
 * feet stand: the median over the frames with a planted heel or toe (on =
 * 1: seen, not held) of the lowest one's height, less
 * KIRE_HEEL_ABOVE_SOLE. find_floor put it under the heels' lowest points,
 * which BlazePose's tremble takes centimetres below where a planted foot
 * stands; pulled down onto it, a planted foot stretched its leg, the knee
 * went straight (the mocap kick from the front: its knees bent 8 and 13
 * degrees on average against the truth's 33 and 42 and BlazePose's 28 and
 * 38; 23 and 28 now) and a foot beyond the leg's reach could not stay on
 * its footprint. Over the 17 ground-truth clips (means), PA-MPJPE 78.95 ->
 * 78.47 mm, foot sliding 1.92 -> 1.81 mm/frame, floating 1.63 -> 1.13 mm.
 * The median of every planted point's heights did better there (78.48,
 * 1.76, 0.77) but a foot raised slowly while planted (under the let-go
 * height) lifted the floor off the other, which then stretched its leg
 * and slid (test_fit_lands_on_time 1.7 -> 3.2 mm/frame; 2.3 now); each run
 * locked at its own height instead of on the floor, PA-MPJPE 78.88 and
 * floating 6.95. Returns how far it moved (m); buf: n doubles. */
static double floor_on_footprints(clip *c, const int point[4], const uint8_t *on, double *buf)
{
    int n = c->n, m = 0;
    for (int i = 0; i < n; i++) {
        double lo = HUGE_VAL;
        for (int p = 0; p < 4; p++)
            if (on[p * n + i] == 1) lo = fmin(lo, c->P[i * N33 + point[p]].y);
        if (lo < HUGE_VAL) buf[m++] = lo;
    }
    if (m < 2) return 0;
    qsort(buf, (size_t)m, sizeof *buf, cmpd);
    double dy = buf[m / 2] - KIRE_HEEL_ABOVE_SOLE;
    for (int i = 0; i < n * N33; i++) c->P[i].y -= dy;
    c->cam.y -= dy; /* the picture kept */
    return dy;
}

/* Stage 5: contacts, the floor onto the footprints (floor_y, the floor
 * found in camera axes, goes up with it), the body moved onto its planted
 * feet, the feet locked and kept above the floor (Y = 0); returns the
 * frames with a planted heel. */
static int plant_feet(clip *c, double leg_hz, double *floor_y, double *buf)
{
    int n = c->n, ramp = (int)lround(0.1 * c->fps), frames = 0;
    uint8_t *on = malloc((size_t)n * 5); /* heels' and toes' contacts, then a spare */
    v3 *cor = malloc((size_t)n * 7 * sizeof *cor);
    double *wt = malloc((size_t)n * 5 * sizeof *wt), *sw = malloc((size_t)n * 5 * sizeof *sw);
    if (!on || !cor || !wt || !sw) goto done;
    v3 *back = cor, *front = cor + 2 * n, *tmp = cor + 4 * n;
    double *weight = wt, *wtmp = wt + 2 * n;
    /* Image speeds of the left heel, left toe, right heel, right toe; the other foot's stiller point's. */
    static const int point[4] = {KIRE_LM_LEFT_HEEL, KIRE_LM_LEFT_FOOT_INDEX, KIRE_LM_RIGHT_HEEL, KIRE_LM_RIGHT_FOOT_INDEX};
    double body_px = body_pixels(c, buf), *vimg = sw, *still = sw + 4 * (size_t)n;
    for (int p = 0; p < 4; p++) image_speed(c, point[p], body_px, vimg + p * n);
    for (int side = 0; side < 2; side++) {
        const double *oh = vimg + 2 * (1 - side) * n, *ot = oh + n;
        for (int i = 0; i < n; i++) still[i] = fmin(oh[i], ot[i]);
        for (int p = 2 * side; p < 2 * side + 2; p++) detect_contact(c, point[p], 0, vimg + p * n, still, on + p * n);
    }
    hold_unseen(c, point, on, buf);
    split_steps(c, point, body_px, on, buf);
    for (int p = 0; p < 4; p++) {
        memcpy(on + 4 * n, on + p * n, (size_t)n);
        space_footprints(c, point[p], body_px, on + p * n);
        land_on_time(c, point[p], body_px, on + 4 * n, on + p * n);
    }
    for (int side = 0; side < 2; side++)
        for (int i = 0; i < n; i++) frames += on[2 * side * n + i] != 0;
    *floor_y += floor_on_footprints(c, point, on, buf);
    for (int pass = 0; pass < 2; pass++) {
        for (int side = 0; side < 2; side++)
            foot_correction(c, side, on + 2 * side * n, on + (2 * side + 1) * n, ramp, back + side * n, front + side * n,
                            weight + side * n, tmp, wtmp);
        if (pass == 0) {
            root_from_contacts(c, back, weight, buf);
            continue;
        }
        settle_correction(c, back, weight, leg_hz, buf);
        settle_correction(c, front, weight, leg_hz, buf);
        for (int side = 0; side < 2; side++) {
            int heel = side ? KIRE_LM_RIGHT_HEEL : KIRE_LM_LEFT_HEEL, toe = side ? KIRE_LM_RIGHT_FOOT_INDEX : KIRE_LM_LEFT_FOOT_INDEX, ank = side ? KIRE_LM_RIGHT_ANKLE : KIRE_LM_LEFT_ANKLE;
            for (int i = 0; i < n; i++) {
                c->P[i * N33 + ank] = add(c->P[i * N33 + ank], back[side * n + i]);
                c->P[i * N33 + heel] = add(c->P[i * N33 + heel], back[side * n + i]);
                c->P[i * N33 + toe] = add(c->P[i * N33 + toe], front[side * n + i]);
            }
        }
    }
    for (int side = 0; side < 2; side++) { /* never below the floor */
        int heel = side ? KIRE_LM_RIGHT_HEEL : KIRE_LM_LEFT_HEEL, toe = side ? KIRE_LM_RIGHT_FOOT_INDEX : KIRE_LM_LEFT_FOOT_INDEX, ank = side ? KIRE_LM_RIGHT_ANKLE : KIRE_LM_LEFT_ANKLE;
        for (int i = 0; i < n; i++) {
            double lo = fmin(c->P[i * N33 + heel].y, c->P[i * N33 + toe].y) - KIRE_HEEL_ABOVE_SOLE;
            if (lo < 0)
                for (int p = 0; p < 3; p++) c->P[i * N33 + (p == 0 ? heel : p == 1 ? toe : ank)].y -= lo;
        }
    }
done:
    free(on);
    free(cor);
    free(wt);
    free(sw);
    return frames;
}

/* Stage 4a: the clip turned upright about the camera (up: the world's up in
 * camera axes), then camera axes (x right, y down, z forward) -> world (X
 * right, Y up, Z toward the camera); R: the camera's rotation world ->
 * camera, G^T then the flip. Returns the turn (degrees). */
static double turn_upright(clip *c, v3 up, m3 *R)
{
    m3 G = turn_matrix(up, V(0, -1, 0));
    for (size_t i = 0; i < (size_t)c->n * N33; i++) {
        v3 p = mv(&G, c->P[i]);
        c->P[i] = V(p.x, -p.y, -p.z);
    }
    for (int r = 0; r < 3; r++)
        for (int q = 0; q < 3; q++) R->m[r][q] = G.m[q][r] * (q == 0 ? 1 : -1);
    return acos(fmax(-1, fmin(1, -up.y))) * 180 / M_PI;
}

kire_status kire_fit_clip_targets(const kire_landmarks *lm, int first, int last, const uint8_t *cut,
                                  const kire_fit_camera *cam, const kire_fit_opts *o, v3 *T, kire_fit_info *fi,
                                  kire_error *err)
{
    int n = last - first + 1;
    clip c = {n, lm->fps > 0 ? lm->fps : 30, lm->present + first, cut, T, NULL, NULL, cam->focal, cam->cx, cam->cy, {0, 0, 0}, NULL, NULL, NULL};
    int cuts = 0;
    for (int i = 0; i < n; i++) cuts += cut[i] != 0;
    c.px = malloc((size_t)n * N33 * sizeof *c.px);
    c.vis = malloc((size_t)n * N33 * sizeof *c.vis);
    double *buf = malloc((size_t)(n > 64 ? n : 64) * 16 * sizeof *buf), *shot_h = malloc((size_t)n * sizeof *shot_h);
    v3 *root = malloc((size_t)n * sizeof *root);
    c.shift = cuts ? calloc((size_t)n, sizeof *c.shift) : NULL;
    c.turn = cuts ? calloc((size_t)n, sizeof *c.turn) : NULL;
    if (!c.px || !c.vis || !buf || !shot_h || !root || (cuts && (!c.shift || !c.turn))) {
        free(c.px), free(c.vis), free(buf), free(shot_h), free(root), free(c.shift), free(c.turn);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory solving the clip (%d frames)", n);
    }
    /* Stage 1: camera-frame points. */
    double *w = buf + 13 * (size_t)n;
    for (int i = 0; i < n; i++) {
        int f = first + i;
        const float *im = &lm->image[(size_t)f * N33 * 5];
        for (int k = 0; k < N33; k++) {
            const float *wl = &lm->world[((size_t)f * N33 + k) * 3];
            c.px[i * N33 + k][0] = im[k * 5];
            c.px[i * N33 + k][1] = im[k * 5 + 1];
            c.vis[i * N33 + k] = lm->present[f] ? im[k * 5 + 3] : 0;
            T[i * N33 + k] = lm->present[f] ? V(wl[0], wl[1], wl[2]) : V(0, 0, 0);
        }
    }
    /* Stage 2 on hip-relative points (the root is not solved yet). */
    repair_spikes(&c, body_pixels(&c, buf));
    fi->swaps_repaired = relabel_facing(&c, buf);
    fi->swaps_repaired += relabel_legs(&c, body_pixels(&c, buf));
    fi->swaps_repaired += repair_swaps(&c, buf);
    bridge_lost_feet(&c);
    v3 up = o->upright ? upright_axis(&c) : V(0, -1, 0);
    solve_roots(&c, root, w);
    /* Stage 3: the roots placed, then the pull to the rays, the arms along them. */
    place_roots(&c, root, w, o, buf);
    pull_to_rays(&c, o->reproj_weight);
    arms_onto_rays(&c, o->reproj_weight, buf);
    m3 R;
    fi->lean_deg = turn_upright(&c, up, &R);
    smooth_clip(&c, o, buf);
    /* Stage 4b and 5. */
    double floor_y = find_floor(&c, buf);
    for (size_t i = 0; i < (size_t)n * N33; i++) T[i].y -= floor_y;
    c.cam = V(0, -floor_y, 0);
    if (cuts) { /* the footprints that level the camera, each from its own shot's floor */
        shot_floors(&c, shot_h, buf);
        c.shot_floor = shot_h;
    }
    if (o->upright) fi->floor_level_deg = level_floor(&c, &R);
    if (cuts || fi->floor_level_deg > 0) floor_y += shots_on_floor(&c, shot_h, buf); /* else on it already */
    memcpy(fi->camera.R, R.m, sizeof R.m);
    fi->contact_frames = o->contacts ? plant_feet(&c, LEG_MAX_SHARE * o->smooth_max_hz, &floor_y, buf) : 0;
    if (cuts) shots_go_on(&c);
    for (int i = 1, k = 0; cuts && i < n && k < KIRE_FIT_CUTS_LISTED; i++)
        if (cut[i]) {
            fi->shot_turn_deg[k] = c.turn[i] * 180 / M_PI;
            fi->shot_shift[k][0] = c.shift[i].x, fi->shot_shift[k][1] = c.shift[i].y, fi->shot_shift[k++][2] = c.shift[i].z;
        }
    fi->floor_offset = floor_y;
    free(c.px), free(c.vis), free(buf), free(shot_h), free(root), free(c.shift), free(c.turn);
    return KIRE_OK;
}
