/*
 * kire/silhouette.h — the seed's own feature points (seed method, stage 2;
 * issue 16), from a person's silhouette: its centroid, its principal axis
 * of inertia, its outer contour, and the local maxima of the contour's
 * distance from the centroid (the parts that stick out: head, hands,
 * feet). Internal while the estimator that uses it is being built.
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
 * top, hand tips and toe tips, in the frames where each sticks out (hands: more than
 * 60 px from the hips-neck segment; the head and toes always), how often the nearest maximum
 * is within within_px, and the mean distance. */
typedef struct kire_sil_truth_score {
    int frames;
    int out[5], hit[5];            /* head top, left hand, right hand, left toe, right toe */
    double mean_px[5];
} kire_sil_truth_score;

/* Tracks video with BlazePose's segmentation on (models: track's), takes each frame's
 * silhouette from its mask, and scores its maxima against truth_json. */
kire_status kire_silhouette_score_clip(const char *video, const char *truth_json, const kire_track_opts *track, double within_px,
                                       kire_sil_truth_score *out, kire_error *err);

#ifdef __cplusplus
}
#endif
#endif
