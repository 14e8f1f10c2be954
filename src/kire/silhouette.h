/*
 * kire/silhouette.h — the seed's own feature points (seed method, stage 2;
 * issue 16), from a person's silhouette: its centroid, its principal axis
 * of inertia, its outer contour, and the local maxima of the contour's
 * distance from the centroid (the parts that stick out: head, hands,
 * feet), tracked through time and lifted onto a body (kire_track_opts.estimator =
 * KIRE_ESTIMATOR_SILHOUETTE).
 *
 * Pixels: x right, y down, the centre of pixel (c, r) at (c, r), as in
 * kire/image.h. A silhouette is width*height bytes, non-zero = person.
 */
#ifndef KIRE_SILHOUETTE_H
#define KIRE_SILHOUETTE_H

#include "kire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KIRE_SIL_MAX_EXTREMA 16

/* Settings of kire_silhouette_features. */
typedef struct kire_sil_opts {
    double smooth_px;          /* the distance curve is smoothed over this arc length, pixels (default 5) */
    double prominence;         /* a maximum rises this fraction of the median distance above the curve's lower
                                  neighbouring minima (default 0.08) */
    double min_separation;     /* maxima at least this fraction of the contour apart (default 0.03) */
    int keep_largest;          /* 1 (default): only the largest 8-connected region is the person */
    double head_weight;        /* the curve is the distance from the centroid plus this times the distance from
                                  the head top, the contour point farthest up (the seed's two distances; default
                                  0.5; the head top is then kept as a maximum of its own) */
} kire_sil_opts;

void kire_sil_opts_default(kire_sil_opts *o);

/* A point of the contour that sticks out. */
typedef struct kire_sil_extremum {
    float x, y;                /* pixels */
    float distance;            /* from the centroid, pixels */
    float prominence;          /* pixels */
    int contour_index;
} kire_sil_extremum;

/* One frame's features. contour is owned (kire_sil_features_free). */
typedef struct kire_sil_features {
    int area;                  /* pixels of the person */
    double cx, cy;             /* centroid, pixels */
    double axis_angle;         /* the principal axis (long axis) against +x, radians in (-pi/2, pi/2], y down */
    double axis_major, axis_minor; /* standard deviations along and across it, pixels */
    int n_contour;
    int (*contour)[2];         /* [n_contour] the outer boundary, 8-connected, in order (clockwise on screen) */
    int n_extrema;
    kire_sil_extremum extrema[KIRE_SIL_MAX_EXTREMA]; /* by prominence, largest first */
    int head;                  /* index into extrema of the one farthest up (along the principal axis or its
                                  normal, whichever is nearer the image's up), -1 if none */
} kire_sil_features;

/* The features of a silhouette (width x height bytes, non-zero = person).
 * KIRE_ERR_NO_PERSON when it is empty, KIRE_ERR_ARG, KIRE_ERR_NOMEM. work
 * may be NULL, or a buffer of 2*width*height ints reused across frames (so
 * a clip's frames allocate nothing but their contours). */
kire_status kire_silhouette_features(const unsigned char *mask, int width, int height, const kire_sil_opts *opts,
                                     int *work, kire_sil_features *out, kire_error *err);
void kire_sil_features_free(kire_sil_features *f);

/* A silhouette from per-pixel person probabilities prob[n] (BlazePose's
 * segmentation mask, kire_pose_result.mask): mask[i] = prob[i] > threshold. */
void kire_silhouette_from_mask(const float *prob, size_t n, float threshold, unsigned char *mask);

/* How the feature points match a clip's truth (kire render-demo's truth file): for the head
 * top, hand tips and toe tips, in the frames where each sticks out (hands: more than 60 px from
 * the hips-neck segment; the head and toes always), how often a point is within within_px, and
 * the mean distance; [0] the nearest contour maximum, [1] the tracked point (the silhouette
 * estimator), [2] BlazePose's own (index finger, foot index; none for the head top). */
typedef struct kire_sil_truth_score {
    int frames[3];
    int out[3][5], hit[3][5];      /* head top, left hand, right hand, left toe, right toe */
    double mean_px[3][5];
} kire_sil_truth_score;

/* Runs video through the silhouette estimator (track's settings, estimator forced) and through
 * BlazePose, and scores both against truth_json. */
kire_status kire_silhouette_score_clip(const char *video, const char *truth_json, const kire_track_opts *track, double within_px,
                                       kire_sil_truth_score *out, kire_error *err);

/* ---- skin regions (skin.c) ---- */

/* A chroma model of the person's skin, learned from the face: a Gaussian in (Cb, Cr). */
typedef struct kire_skin_model {
    int samples;               /* pixels learned from */
    int frames;                /* frames learned from */
    double mean[2], icov[3];   /* mean (Cb, Cr) and inverse covariance (xx, xy, yy) */
    double cov[3];
    double sum[2], sum2[3];    /* running sums while learning */
} kire_skin_model;

/* Adds the pixels of the face disk (centre, radius in pixels) that are in the silhouette to m;
 * kire_skin_finish makes the model usable (after enough frames, see estimator.c). */
void kire_skin_learn(kire_skin_model *m, const kire_image *img, const unsigned char *mask, double cx, double cy,
                     double radius);
/* 1 when m now has a usable model; 0 when too few pixels or a grey, colourless face (skin is then
 * not used). */
int kire_skin_finish(kire_skin_model *m);

/* The share of the silhouette's pixels in the disk that are skin; -1 when none is in the silhouette. */
double kire_skin_fraction(const kire_skin_model *m, const kire_image *img, const unsigned char *mask, double cx, double cy,
                          double radius);

/* A skin region: its centre and area, pixels. */
typedef struct kire_skin_region {
    float x, y;
    int area;
} kire_skin_region;

/* Skin-coloured regions (4-connected) of the silhouette, the largest first, at least min_area
 * pixels, other than those centred within face_r of the face point (fx, fy); returns how many (at
 * most max). 0 when the skin covers most of the silhouette (a model that does not separate skin from
 * clothes). work: 2*W*H ints. */
int kire_skin_regions(const kire_skin_model *m, const kire_image *img, const unsigned char *mask, double fx, double fy,
                      double face_r, int min_area, int *work, kire_skin_region *out, int max);

/* ---- tracking of the five points (points.c) ---- */

/* A candidate for a tracked point in one frame. */
typedef struct kire_sil_candidate {
    float x, y;
    int skin;                  /* 1: a skin region off the contour's maxima (a hand in front of the body) */
    int near_skin;             /* a contour maximum at a skin region (a hand's tip) */
    int is_head;               /* the features' head maximum */
} kire_sil_candidate;

typedef struct kire_sil_tracker {
    int started;
    double facing;             /* +1: the person faces the camera (their left on the image's right), -1 away */
    double pos[KIRE_SIL_POINTS][2], vel[KIRE_SIL_POINTS][2];
    int misses[KIRE_SIL_POINTS];
    double last_cx, last_cy;
    int have_seeds;
    double seed[KIRE_SIL_POINTS][2];
} kire_sil_tracker;

/* The body frame of one silhouette in pixels: hip centre, unit up, unit image-right across the body,
 * and the body's height in pixels. */
typedef struct kire_sil_body {
    double hx, hy, ux, uy, rx, ry, height_px;
} kire_sil_body;

/* The body frame from the features (centroid, axis, head) and the body height in pixels. */
void kire_sil_body_frame(const kire_sil_features *f, double height_px, kire_sil_body *b);

/* Starts a tracker; seeds (pixels of the five points in the first frame, KIRE_SIL_HEAD order) may be NULL. */
void kire_sil_tracker_init(kire_sil_tracker *t, const double (*seeds)[2]);

/* Assigns this frame's candidates to the five points (an optimal assignment against each point's
 * prediction, with a motion model and the body's layout), updates t, and writes the points and
 * whether each was seen. */
void kire_sil_tracker_step(kire_sil_tracker *t, const kire_sil_body *b, const kire_sil_candidate *c, int n,
                           float point[KIRE_SIL_POINTS][2], int found[KIRE_SIL_POINTS]);

/* The minimum-cost assignment of an n x m cost matrix (row-major, n <= m): col[i] for row i. */
void kire_assign_min_cost(const double *cost, int n, int m, int *col);

/* ---- lifting onto a body (lift.c) ---- */

/* A BlazePose-shaped result (33 image and world points) from the tracked points, on a body of
 * height_m metres: torso from the body frame, arms and legs by two-bone IK in the image plane (knees
 * forward), face and hands from the head and the arms. */
void kire_sil_lift(const kire_sil_body *b, double facing, const float point[KIRE_SIL_POINTS][2],
                   const int found[KIRE_SIL_POINTS], double height_m, kire_pose_result *r);

/* ---- background (background.c) ---- */

/* The per-pixel median of about 25 frames spread over [start, end) of video (RGB, width x height),
 * into bg (allocated); progress (may be NULL) sees stage "background" and may cancel
 * (KIRE_ERR_INTERRUPTED). KIRE_ERR_IO/FORMAT from the video, KIRE_ERR_NOMEM. */
kire_status kire_background_estimate(const char *video, double start, double end, kire_progress_fn progress, void *user,
                                     kire_image *bg, kire_error *err);

/* mask[i] = 1 where img differs from bg by more than threshold (the largest channel difference,
 * 0..255), then a 3x3 majority filter. */
void kire_background_subtract(const kire_image *img, const kire_image *bg, int threshold, unsigned char *mask,
                              unsigned char *tmp);

/* Appends f (NULL: nobody found) at time to t, the contour thinned to every second point (draw.c). */
kire_status kire_silhouette_track_add(kire_silhouette_track *t, double time, const kire_silhouette_frame *f, kire_error *err);

/* ---- the estimator (estimator.c) ---- */

typedef struct kire_sil_estimator kire_sil_estimator;

/* Reads the seeds, estimates the background when asked (for the video at path), and starts the tracker. */
kire_status kire_sil_estimator_create(const char *path, const kire_track_opts *o, const kire_video_info *info,
                                      kire_sil_estimator **out, kire_error *err);
/* One frame: the silhouette (from prob when given, BlazePose's mask, else from the background), its
 * features, skin, tracking and lifting into r; *sf points to this frame's features (valid until the
 * next call), NULL when nobody is found. */
kire_status kire_sil_estimator_frame(kire_sil_estimator *e, const kire_image *img, const float *prob, kire_pose_result *r,
                                     const kire_silhouette_frame **sf, kire_error *err);
void kire_sil_estimator_free(kire_sil_estimator *e);

#ifdef __cplusplus
}
#endif
#endif
