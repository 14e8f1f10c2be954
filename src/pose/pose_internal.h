/* pose_internal.h — the BlazePose stages, shared by the pose/ files. */
#ifndef KIRE_POSE_INTERNAL_H
#define KIRE_POSE_INTERNAL_H

#include "kire/pose.h"

#define POSE_ANCHORS 2254
#define POSE_DET_SIZE 224
#define POSE_LM_SIZE 256
#define POSE_LM_ALL 39     /* 33 landmarks + 2 aux (tracking) + 4 unused */
#define POSE_HEATMAP 64

/* A detection in normalised image coordinates (box = face box). */
typedef struct pose_detection {
    float xmin, ymin, w, h;
    float kp[4][2];
    float score;
} pose_detection;

/* All clusters of weighted NMS, best first; returns how many (<= max_out). */
int pose_decode_detections(const float *boxes, const float *scores, const float anchors[POSE_ANCHORS][2],
                           float min_score, float nms_iou, pose_detection *out, int max_out);

/* Anchors (x, y centres; sizes are 1) in detector input coordinates [0,1]. */
void pose_anchors(float anchors[POSE_ANCHORS][2]);

/* Decodes raw detector outputs and returns the first weighted-NMS cluster
 * (highest score) in letterboxed [0,1] coordinates. 0 if none. */
int pose_decode_detection(const float *boxes, const float *scores, const float anchors[POSE_ANCHORS][2],
                          float min_score, float nms_iou, pose_detection *out);

/* Rotated ROI (pixels) from a centre point and a scale/rotation point (pixels):
 * side = 2 * |p1 - p0| * scale, rotation so that p1 points up. */
kire_rect pose_roi_from_points(float x0, float y0, float x1, float y1, float scale);

/* Pads a rect to the tensor's aspect ratio (1.0 here); returns padding
 * fractions [left, top, right, bottom]. */
void pose_pad_roi(kire_rect *r, float pad[4]);

/* Crop: sample the rect into an n x n RGB tensor as floats value*scale+offset. */
void pose_crop(const kire_image *img, const kire_rect *r, int n, kire_border border, float scale, float offset,
               uint8_t *scratch, float *tensor);

/* One-euro filter (MediaPipe's OneEuroFilter + LowPassFilter, float state). */
typedef struct pose_lowpass {
    int initialized;
    float raw, stored;
} pose_lowpass;

typedef struct pose_one_euro {
    double frequency, min_cutoff, beta, derivate_cutoff;
    double last_time;     /* seconds; < 0 = none */
    pose_lowpass x, dx;
} pose_one_euro;

void pose_one_euro_init(pose_one_euro *f, double min_cutoff, double beta, double derivate_cutoff);
double pose_one_euro_apply(pose_one_euro *f, double t, double value_scale, double value);
float pose_lowpass_apply(pose_lowpass *f, float alpha, float value);

/* One landmark-model run's estimate in the frame (looks.c): image-normalised
 * x, y, z, visibility, presence; world landmarks rotated by the ROI angle (m). */
typedef struct pose_look {
    float lm[POSE_LM_ALL][5];
    float world[KIRE_POSE_N][3];
} pose_look;

/* The landmark whose mirror image landmark k is (left <-> right; the nose and the aux points are their own). */
int pose_mirror_of(int k);

/* a combined with a second look b (changed): b's labels turned to face the
 * way a does, then averaged in with weight 0.5 while the two torsos lie
 * within 0.15 torso lengths of each other, less as they part, none from 0.4.
 * W, H: the frame's size (px). */
void pose_combine_looks(pose_look *a, pose_look *b, float W, float H);

#endif
