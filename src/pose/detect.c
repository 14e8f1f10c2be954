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

/* Full weighted non-max suppression: clusters in order of their top score. */
int pose_decode_detections(const float *boxes, const float *scores, const float anchors[POSE_ANCHORS][2],
                           float min_score, float nms_iou, pose_detection *out, int max_out)
{
    static const float S = (float)POSE_DET_SIZE;
    pose_detection *cand = malloc(POSE_ANCHORS * sizeof *cand);
    unsigned char *used = calloc(POSE_ANCHORS, 1);
    if (!cand || !used) {
        free(cand);
        free(used);
        return 0;
    }
    int n = 0;
    for (int i = 0; i < POSE_ANCHORS; i++) {
        float logit = scores[i];
        logit = logit < -100.0f ? -100.0f : (logit > 100.0f ? 100.0f : logit);
        float sc = 1.0f / (1.0f + expf(-logit));
        const float *r = boxes + (size_t)i * 12;
        float w = r[2] / S, h = r[3] / S;
        if (sc < min_score || !(w >= 0) || !(h >= 0)) continue;
        pose_detection *c = &cand[n++];
        float xc = r[0] / S + anchors[i][0], yc = r[1] / S + anchors[i][1];
        c->w = w;
        c->h = h;
        c->xmin = xc - w / 2;
        c->ymin = yc - h / 2;
        for (int k = 0; k < 4; k++) {
            c->kp[k][0] = r[4 + 2 * k] / S + anchors[i][0];
            c->kp[k][1] = r[5 + 2 * k] / S + anchors[i][1];
        }
        c->score = sc;
    }
    int n_out = 0;
    while (n_out < max_out) {
        int top = -1;
        for (int i = 0; i < n; i++)
            if (!used[i] && (top < 0 || cand[i].score > cand[top].score)) top = i;
        if (top < 0) break;
        double sum_w = 0, acc[12] = {0};
        const pose_detection T = cand[top];
        for (int i = 0; i < n; i++) {
            if (used[i] || (i != top && iou(&cand[i], &T) <= nms_iou)) continue;
            used[i] = 1;
            const pose_detection *c = &cand[i];
            double wgt = c->score;
            sum_w += wgt;
            acc[0] += wgt * c->xmin;
            acc[1] += wgt * c->ymin;
            acc[2] += wgt * (c->xmin + c->w);
            acc[3] += wgt * (c->ymin + c->h);
            for (int k = 0; k < 4; k++) {
                acc[4 + 2 * k] += wgt * c->kp[k][0];
                acc[5 + 2 * k] += wgt * c->kp[k][1];
            }
        }
        pose_detection *o = &out[n_out++];
        *o = T;
        o->xmin = (float)(acc[0] / sum_w);
        o->ymin = (float)(acc[1] / sum_w);
        o->w = (float)(acc[2] / sum_w) - o->xmin;
        o->h = (float)(acc[3] / sum_w) - o->ymin;
        for (int k = 0; k < 4; k++) {
            o->kp[k][0] = (float)(acc[4 + 2 * k] / sum_w);
            o->kp[k][1] = (float)(acc[5 + 2 * k] / sum_w);
        }
        o->score = T.score;
    }
    free(cand);
    free(used);
    return n_out;
}

int pose_decode_detection(const float *boxes, const float *scores, const float anchors[POSE_ANCHORS][2],
                          float min_score, float nms_iou, pose_detection *out)
{
    return pose_decode_detections(boxes, scores, anchors, min_score, nms_iou, out, 1);
}
