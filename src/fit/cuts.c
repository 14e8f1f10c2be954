/*
 * cuts.c — where the person jumps across the picture: a cut in an edited
 * video, or the tracker losing one person and finding another (several
 * people in view). No body moves a torso and a half in a frame, nor
 * doubles its size in the picture in a tenth of a second, so such a jump
 * of the hips (image pixels, in units of the torso's length there) starts
 * a new shot. The whole-clip solve does not smooth across a cut: each
 * shot's motion stays its own instead of being smeared into the next.
 *
 * A jump that comes back within MIN_SHOT_S (a landmark glitch) is not a
 * cut: the solve's robust smoothing takes those.
 */
#include "fit_internal.h"

/* Largest move of the hips between neighbouring frames (torso lengths), and
 * how much more per second of missing frames between them (a person may
 * walk or run on while unseen). */
#define CUT_MOVE 1.5
#define CUT_MOVE_PER_S 6.0
/* Largest change of the torso's size in the picture within CUT_SCALE_S. */
#define CUT_SCALE 1.7
#define CUT_SCALE_S 0.1
/* The shortest shot (s) on either side of a cut. */
#define MIN_SHOT_S 0.3

/* The hips' midpoint (px) and the torso's length (px, shoulders' midpoint to hips') of frame f. */
static double torso_px(const kire_landmarks *lm, int f, double hip[2])
{
    const float *im = &lm->image[(size_t)f * KIRE_POSE_N * 5];
    const float *ls = &im[KIRE_LM_LEFT_SHOULDER * 5], *rs = &im[KIRE_LM_RIGHT_SHOULDER * 5];
    const float *lh = &im[KIRE_LM_LEFT_HIP * 5], *rh = &im[KIRE_LM_RIGHT_HIP * 5];
    hip[0] = 0.5 * (lh[0] + rh[0]), hip[1] = 0.5 * (lh[1] + rh[1]);
    return hypot(0.5 * (ls[0] + rs[0]) - hip[0], 0.5 * (ls[1] + rs[1]) - hip[1]);
}

/* Whether the person of present frame b is not the one of present frame a (a < b). */
static int jumps(const kire_landmarks *lm, int a, int b)
{
    double ha[2], hb[2];
    double sa = torso_px(lm, a, ha), sb = torso_px(lm, b, hb), s = fmax(sa, sb), dt = lm->time[b] - lm->time[a];
    if (!(s > 1) || !(fmin(sa, sb) > 0)) return 0;
    double move = hypot(hb[0] - ha[0], hb[1] - ha[1]) / s;
    return move > CUT_MOVE + CUT_MOVE_PER_S * dt || (dt <= CUT_SCALE_S && s / fmin(sa, sb) > CUT_SCALE);
}

/* The next candidate cut after frame f (cut[] over frames first..), or -1. */
static int next_candidate(const uint8_t *cut, int first, int last, int f)
{
    for (int g = f + 1; g <= last; g++)
        if (cut[g - first]) return g;
    return -1;
}

int kire_fit_find_cuts(const kire_landmarks *lm, int first, int last, uint8_t *cut)
{
    int prev = -1, kept = 0;
    for (int f = first; f <= last; f++) { /* candidates: every jump */
        cut[f - first] = lm->present[f] && prev >= 0 && jumps(lm, prev, f);
        if (lm->present[f]) prev = f;
    }
    /* Each candidate needs a shot of MIN_SHOT_S on both sides (to the neighbouring candidates, kept
     * or not: a jump out and back is no cut at either end). */
    double min_shot = MIN_SHOT_S - 0.5 / (lm->fps > 0 ? lm->fps : 30);
    int before = first; /* the previous candidate (or the first frame) */
    for (int f = next_candidate(cut, first, last, first - 1); f >= 0;) {
        int after = next_candidate(cut, first, last, f);
        int keep = lm->time[f - 1] - lm->time[before] >= min_shot &&
                   lm->time[after >= 0 ? after - 1 : last] - lm->time[f] >= min_shot;
        cut[f - first] = (uint8_t)keep;
        kept += keep;
        before = f, f = after;
    }
    return kept;
}
