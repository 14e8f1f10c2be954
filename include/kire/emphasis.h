/*
 * kire/emphasis.h — kire emphasis (seed 3.2 and beyond): each motion
 * block's control-point frames move toward the block's start through a
 * monotone time map, so the path is covered early and eases into its end.
 *
 * Blocks follow the motion's own beats (kire_segment_limb: the seed's stops
 * and acute turns, plus the limb's speed minima), so each movement gets
 * its own snap. The time map's exponent is the seed's 1 + 1.5 strength, or
 * more where the block's own speed peak would stay later than
 * 0.4 / (1 + strength) of it (a punch that accelerates to its end).
 *
 * The path is kept: the effector is re-timed along its own trajectory —
 * the hand relative to its shoulder (the limb's root joint) in world axes,
 * the foot in the world — between frames the C1 cubic through them
 * (kire_trajectory_at), never re-splined in space. The whole limb follows
 * by two-bone IK from the unchanged shoulder or hip, the elbow or knee
 * keeping its own (re-timed) bend direction; only the limb's joint
 * rotations change, so bone lengths stay exact and the skeleton, joint
 * order and channels are the input's. Where the cubic between two frames
 * swings past the limb's full reach the limb stays straight (a few mm at
 * most). Block boundaries keep their frames and poses; strength 0 gives the
 * input back. Feet are re-timed only while airborne.
 *
 * The ceiling: a re-timed block's peak speed stays under a multiple of its
 * own input peak and a limit per limb; where it would not, that block's
 * re-timing eases toward the input until it fits (feet likewise stay
 * within reach of the hip).
 *
 * Beyond the paper: the Cartoon Animation Filter (Wang et al. 2006,
 * x* = x - A * sigma^2 * (x convolved with the Laplacian of a Gaussian):
 * anticipation and follow-through), holds (stops stretched in time, whole
 * body), and stepped output on twos or threes.
 */
#ifndef KIRE_EMPHASIS_H
#define KIRE_EMPHASIS_H

#include "kire/blocks.h"
#include "kire/body.h"
#include "kire/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kire_emphasis_opts {
    double strength;          /* 0 = none, 1 = default, up to 3 */
    kire_block_opts blocks;   /* segmentation settings */
    const char *limbs;        /* limb override (kire_limbs_find), NULL = by name */
    unsigned limb_mask;       /* bit per kire_limb_kind; default all four */
    double cartoon;           /* Cartoon Animation Filter amount A (0 = off) */
    double cartoon_sigma;     /* its Gaussian, seconds (default 0.05) */
    double hold;              /* stretch stops by this fraction of their length (0 = off) */
    int step;                 /* 1 = every frame, 2 = on twos, 3 = on threes */
    /* The ceiling: in each re-timed block the limb's peak speed (the hand
     * relative to its shoulder, the foot in the world) stays at most
     * ceiling times the block's own input peak, and at most the limb's
     * limit (or the input's own peak where that is faster already); where
     * it would go faster, that block's re-timing is eased toward the input
     * until it fits. 0 = no ceiling. */
    double ceiling;           /* default 2 */
    double hand_max_mps;      /* default 12 m/s (a fast punch: 8-12 m/s) */
    double foot_max_mps;      /* default 16 m/s (a martial-arts kick: 12-16 m/s) */
    /* Penetration prevention (kire/body.h), last: hands and forearms out of
     * the body and the head, feet onto the input's floor. On by default. */
    int penetration;          /* 1 (default) or 0 */
    kire_collision_opts body;      /* the collision body (its limbs: the limbs above) */
    kire_penetration_opts pen;
} kire_emphasis_opts;

void kire_emphasis_opts_default(kire_emphasis_opts *o);
/* Named presets: "none", "subtle", "default", "anime", "snappy", "cartoon". */
kire_status kire_emphasis_preset(const char *name, kire_emphasis_opts *o, kire_error *err);
extern const char *const kire_emphasis_preset_names[];

typedef struct kire_limb_report {
    int found, is_hand;
    kire_limb limb;
    double spacing_m;         /* minimum sample spacing used (m) */
    int still_frames;
    kire_blocks blocks;       /* segmentation of the (held) input */
    float *cp_new_frame;      /* [n_cp] control-point frames after emphasis */
    float *warp;              /* [F] for each output frame, the source time it shows (frames) */
    double ceiling, limit_mps; /* the ceiling in force: multiple of the input's peak, absolute m/s */
    int n_limited;            /* re-timed blocks the ceiling eased */
    int n_retimed;            /* blocks (or, for feet, airborne runs) re-timed */
} kire_limb_report;

typedef struct kire_emphasis_report {
    kire_limb_report limb[KIRE_LIMB_COUNT];
    kire_motion base;         /* the input after holds (= input when hold is 0) */
    int have_penetration;     /* the penetration pass ran */
    kire_penetration_report penetration;
} kire_emphasis_report;

/* Emphasises in into out (a new motion). rep (may be NULL) receives the
 * segmentation and timing for plots and metrics; free it with
 * kire_emphasis_report_free. */
kire_status kire_emphasize(const kire_motion *in, const kire_emphasis_opts *opts, kire_motion *out,
                           kire_emphasis_report *rep, kire_error *err);
void kire_emphasis_report_free(kire_emphasis_report *rep);
/* The control points' frames after emphasis, every limb's, rounded to the
 * frames of a to_fps timeline (the motion's own rate times to_fps times
 * its frame time): written to frames (capacity cap), sorted, no repeats;
 * returns the count. */
int kire_emphasis_control_frames(const kire_emphasis_report *rep, double to_fps, int *frames, int cap);

/* ---- metrics ---- */
typedef struct kire_block_metrics {
    int first_frame, last_frame, n_cp;
    double peak_in, peak_out;       /* normalised time to peak speed (0..1) */
    double cover25_in, cover25_out; /* fraction of the path covered in the first 25 % of the block's time */
    double path_dev_mm;             /* max distance of the output from the input path */
} kire_block_metrics;

typedef struct kire_limb_metrics {
    int n_blocks, n_motion_blocks;  /* motion blocks: 3 or more control points */
    kire_block_metrics *block;
    double median_peak_in, median_peak_out, median_cover25_in, median_cover25_out;
    /* The path: each output frame's distance from the input's path (the
     * C1 cubic through its frames, kire_trajectory_at) within its block. */
    double max_path_dev_mm, p95_path_dev_mm;
    /* Per movement, independent of Kire's blocks: segments between the
     * input's local minima of speed (smoothed 0.05 s, segments under 0.1 s
     * merged), median normalised time to peak speed before and after. */
    int n_movements;
    double movement_peak_in, movement_peak_out;
    double peak_speed_in, peak_speed_out; /* fastest frame, m/s */
    int n_over_ceiling;             /* re-timed blocks whose output peak is above their ceiling */
    double reconstruction_rms_mm;   /* reconstruction (no emphasis) vs the trajectory */
} kire_limb_metrics;

typedef struct kire_emphasis_metrics {
    kire_limb_metrics limb[KIRE_LIMB_COUNT];
    double boundary_pose_error_m;   /* max joint displacement at block boundaries */
    double bone_length_change_m;    /* max |length out - length in| over bones and frames */
    double foot_slide_in_mm, foot_slide_out_mm; /* mean horizontal foot speed in contact frames (mm/frame) */
    double max_strength_change_m;   /* max joint displacement over all frames */
} kire_emphasis_metrics;

/* Measures out against the report's base (requires step 1 for per-frame
 * comparisons; boundaries and paths are compared per frame). */
kire_status kire_emphasis_measure(const kire_emphasis_report *rep, const kire_motion *out, kire_emphasis_metrics *m,
                                  kire_error *err);
void kire_emphasis_metrics_free(kire_emphasis_metrics *m);

/* Writes the segmentation, timing and metrics as JSON (atomically). */
kire_status kire_emphasis_write_stats(const char *path, int overwrite, const char *source,
                                      const kire_emphasis_opts *opts, const kire_emphasis_report *rep,
                                      const kire_emphasis_metrics *m, kire_error *err);

/* ---- pictures (cairo) ---- */
typedef struct kire_plot_thumb {
    int frame;                /* frame of the motion it shows */
    const kire_image *image;
} kire_plot_thumb;

/* Draws, like the paper's Fig. 3, each limb's control points coloured by
 * block with boundaries marked (and thumbnails of the frames where the
 * right hand's blocks start and end, when given), and, like Fig. 4, each
 * control point's frame before and after emphasis with the speed curves
 * before and after. Writes a PNG atomically. */
kire_status kire_plot_blocks(const char *png_path, int overwrite, const char *title, const kire_emphasis_report *rep,
                             const kire_motion *out, const kire_plot_thumb *thumbs, int n_thumbs, kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
