/*
 * detect.c — the pose detector's post-processing: SSD anchors, box and
 * keypoint decoding, weighted non-max suppression (MediaPipe's
 * pose_detection_cpu graph options; see docs in README).
 */
#include "pose_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void pose_anchors(float anchors[POSE_ANCHORS][2])
{
    /* Strides 8, 16, 32 (x3 layers merged): 2 anchors per layer per cell. */
    static const int grid[3] = {28, 14, 7}, per_cell[3] = {2, 2, 6};
    int n = 0;
    for (int g = 0; g < 3; g++)
        for (int y = 0; y < grid[g]; y++)
            for (int x = 0; x < grid[g]; x++)
                for (int a = 0; a < per_cell[g]; a++) {
                    anchors[n][0] = (x + 0.5f) / grid[g];
                    anchors[n][1] = (y + 0.5f) / grid[g];
                    n++;
                }
}

static float iou(const pose_detection *a, const pose_detection *b)
{
    float ax1 = a->xmin + a->w, ay1 = a->ymin + a->h, bx1 = b->xmin + b->w, by1 = b->ymin + b->h;
    float ix0 = fmaxf(a->xmin, b->xmin), iy0 = fmaxf(a->ymin, b->ymin);
    float ix1 = fminf(ax1, bx1), iy1 = fminf(ay1, by1);
    if (ix1 <= ix0 || iy1 <= iy0) return 0.0f;
    float inter = (ix1 - ix0) * (iy1 - iy0);
    float uni = a->w * a->h + b->w * b->h - inter;
    return uni > 0 ? inter / uni : 0.0f;
}

int pose_decode_detection(const float *boxes, const float *scores, const float anchors[POSE_ANCHORS][2],
                          float min_score, float nms_iou, pose_detection *out)
{
    /* Find the top-scoring candidate, then average its IoU cluster. */
    int best = -1;
    float best_score = -1.0f;
    static const float S = (float)POSE_DET_SIZE;
    float *score = malloc(POSE_ANCHORS * sizeof *score);
    if (!score) return 0;
    for (int i = 0; i < POSE_ANCHORS; i++) {
        float logit = scores[i];
        logit = logit < -100.0f ? -100.0f : (logit > 100.0f ? 100.0f : logit);
        score[i] = 1.0f / (1.0f + expf(-logit));
        const float *r = boxes + (size_t)i * 12;
        float w = r[2] / S, h = r[3] / S;
        if (score[i] < min_score || !(w >= 0) || !(h >= 0)) {
            score[i] = -1.0f;
            continue;
        }
        if (score[i] > best_score) {
            best_score = score[i];
            best = i;
        }
    }
    if (best < 0) {
        free(score);
        return 0;
    }
    pose_detection cand, top;
    double sum_w = 0, acc[4 + 8] = {0};
    for (int pass = 0; pass < 2; pass++) {
        for (int i = (pass == 0 ? best : 0); i < POSE_ANCHORS; i++) {
            if (score[i] < 0) continue;
            if (pass == 1 && i == best) continue;
            const float *r = boxes + (size_t)i * 12;
            float xc = r[0] / S + anchors[i][0], yc = r[1] / S + anchors[i][1];
            cand.w = r[2] / S;
            cand.h = r[3] / S;
            cand.xmin = xc - cand.w / 2;
            cand.ymin = yc - cand.h / 2;
            for (int k = 0; k < 4; k++) {
                cand.kp[k][0] = r[4 + 2 * k] / S + anchors[i][0];
                cand.kp[k][1] = r[5 + 2 * k] / S + anchors[i][1];
            }
            cand.score = score[i];
            if (pass == 0) top = cand;
            if (iou(&cand, &top) <= nms_iou) continue;
            double wgt = cand.score;
            sum_w += wgt;
            acc[0] += wgt * cand.xmin;
            acc[1] += wgt * cand.ymin;
            acc[2] += wgt * (cand.xmin + cand.w);
            acc[3] += wgt * (cand.ymin + cand.h);
            for (int k = 0; k < 4; k++) {
                acc[4 + 2 * k] += wgt * cand.kp[k][0];
                acc[5 + 2 * k] += wgt * cand.kp[k][1];
            }
            if (pass == 0) break;
        }
    }
    free(score);
    *out = top;
    out->xmin = (float)(acc[0] / sum_w);
    out->ymin = (float)(acc[1] / sum_w);
    out->w = (float)(acc[2] / sum_w) - out->xmin;
    out->h = (float)(acc[3] / sum_w) - out->ymin;
    for (int k = 0; k < 4; k++) {
        out->kp[k][0] = (float)(acc[4 + 2 * k] / sum_w);
        out->kp[k][1] = (float)(acc[5 + 2 * k] / sum_w);
    }
    out->score = top.score;
    return 1;
}
