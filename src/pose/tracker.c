/*
 * tracker.c — the per-frame control flow of MediaPipe's legacy pose graph:
 * detect (first frame / after a loss) or track from the previous frame's
 * smoothed auxiliary landmarks, run the landmark model, decode and refine,
 * project to the image, smooth, and derive the next frame's ROI. With a
 * second look (not MediaPipe's), the landmark model runs twice a frame, on
 * the mirrored crop or on the detector's, and the two estimates are averaged.
 */
#include "pose_internal.h"

#include "kire/clock.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct kire_pose {
    kire_pose_opts opts;
    char model_dir[1024];
    kire_nn_model *det_model, *lm_model;
    kire_nn_session *det, *lm;
    int out_lm, out_flag, out_seg, out_heat, out_world;
    float anchors[POSE_ANCHORS][2];
    uint8_t *scratch;                 /* 256*256*3 crop */
    /* tracking state */
    int have_prev_roi;
    kire_rect prev_roi;
    int have_last_seen;           /* where the person was when last tracked */
    kire_rect last_seen;
    double last_seen_t;
    pose_one_euro f_img[KIRE_POSE_N * 3];
    pose_one_euro f_aux[2 * 3];
    pose_one_euro f_world[KIRE_POSE_N * 3];
    pose_lowpass v_img[KIRE_POSE_N], v_world[KIRE_POSE_N], v_aux[2];
    /* segmentation */
    float *mask, *prev_mask;
    int mask_w, mask_h, have_prev_mask;
    double t_det_ms, t_lm_ms;
    double now;                   /* time of the frame being processed */
};

void kire_pose_opts_default(kire_pose_opts *o)
{
    memset(o, 0, sizeof *o);
    o->model = KIRE_POSE_FULL;
    o->min_detection_confidence = 0.5f;
    o->min_tracking_confidence = 0.5f;
    o->smooth_landmarks = 1;
    o->smooth_segmentation = 1;
    o->backend = KIRE_NN_AUTO;
}

const char *kire_pose_model_name(kire_pose_model_kind k)
{
    switch (k) {
    case KIRE_POSE_LITE: return "lite";
    case KIRE_POSE_HEAVY: return "heavy";
    default: return "full";
    }
}



void kire_pose_free(kire_pose *p)
{
    if (!p) return;
    kire_nn_session_free(p->det);
    kire_nn_session_free(p->lm);
    kire_nn_model_free(p->det_model);
    kire_nn_model_free(p->lm_model);
    free(p->scratch);
    free(p->mask);
    free(p->prev_mask);
    free(p);
}

void kire_pose_reset(kire_pose *p)
{
    p->have_prev_roi = 0;
    p->have_last_seen = 0;
    p->have_prev_mask = 0;
    for (int i = 0; i < KIRE_POSE_N * 3; i++) {
        pose_one_euro_init(&p->f_img[i], 0.05, 80.0, 1.0);
        pose_one_euro_init(&p->f_world[i], 0.1, 40.0, 1.0);
    }
    for (int i = 0; i < 6; i++) pose_one_euro_init(&p->f_aux[i], 0.01, 10.0, 1.0);
    memset(p->v_img, 0, sizeof p->v_img);
    memset(p->v_world, 0, sizeof p->v_world);
    memset(p->v_aux, 0, sizeof p->v_aux);
}

static int find_output(const kire_nn_model *m, const char *name, size_t count)
{
    int i = kire_nn_model_find_output(m, name);
    if (i >= 0 && m->tensors[m->outputs[i]].count == count) return i;
    for (i = 0; i < m->n_outputs; i++)
        if (m->tensors[m->outputs[i]].count == count) return i;
    return -1;
}

static kire_status load(kire_pose *p, const char *file, kire_nn_model **model, kire_nn_session **sess,
                        kire_error *err)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", p->model_dir, file);
    kire_status st = kire_nn_model_load(path, model, err);
    if (st) return st;
    kire_nn_opts no = {p->opts.backend, p->opts.threads};
    st = kire_nn_session_create(*model, &no, sess, err);
    if (st) kire_error_prefix(err, "model %s", path);
    return st;
}

kire_status kire_pose_create(const kire_pose_opts *opts, kire_pose **out, kire_error *err)
{
    *out = NULL;
    kire_pose *p = calloc(1, sizeof *p);
    if (!p) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    if (opts) p->opts = *opts;
    else kire_pose_opts_default(&p->opts);
    snprintf(p->model_dir, sizeof p->model_dir, "%s", p->opts.model_dir ? p->opts.model_dir : kire_default_model_dir());
    char lm_file[64];
    snprintf(lm_file, sizeof lm_file, "pose_landmark_%s.tflite", kire_pose_model_name(p->opts.model));
    kire_status st;
    if ((st = load(p, "pose_detection.tflite", &p->det_model, &p->det, err)) ||
        (st = load(p, lm_file, &p->lm_model, &p->lm, err))) {
        kire_pose_free(p);
        return st;
    }
    /* Check the graphs have the shapes the pipeline expects. */
    const kire_nn_model *d = p->det_model, *l = p->lm_model;
    const kire_nn_tensor *din = &d->tensors[d->inputs[0]], *lin = &l->tensors[l->inputs[0]];
    int ob = find_output(d, "Identity", POSE_ANCHORS * 12), os = find_output(d, "Identity_1", POSE_ANCHORS);
    p->out_lm = find_output(l, "Identity", POSE_LM_ALL * 5);
    p->out_flag = find_output(l, "Identity_1", 1);
    p->out_seg = find_output(l, "Identity_2", POSE_LM_SIZE * POSE_LM_SIZE);
    p->out_heat = find_output(l, "Identity_3", POSE_HEATMAP * POSE_HEATMAP * POSE_LM_ALL);
    p->out_world = find_output(l, "Identity_4", POSE_LM_ALL * 3);
    if (din->count != POSE_DET_SIZE * POSE_DET_SIZE * 3 || lin->count != POSE_LM_SIZE * POSE_LM_SIZE * 3 || ob != 0 ||
        os != 1 || p->out_lm < 0 || p->out_flag < 0 || p->out_seg < 0 || p->out_heat < 0 || p->out_world < 0) {
        kire_pose_free(p);
        return kire_error_set(err, KIRE_ERR_MODEL,
                              "the models in %s are not BlazePose GHUM models (unexpected inputs/outputs); "
                              "run 'make setup' to reinstall them", opts && opts->model_dir ? opts->model_dir : "the model folder");
    }
    p->scratch = malloc(POSE_LM_SIZE * POSE_LM_SIZE * 3);
    if (!p->scratch) {
        kire_pose_free(p);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    pose_anchors(p->anchors);
    kire_pose_reset(p);
    *out = p;
    return KIRE_OK;
}

void kire_pose_last_timing(const kire_pose *p, double *det_ms, double *lm_ms)
{
    if (det_ms) *det_ms = p->t_det_ms;
    if (lm_ms) *lm_ms = p->t_lm_ms;
}
const kire_nn_model *kire_pose_landmark_model(const kire_pose *p) { return p->lm_model; }

const char *kire_pose_backend(const kire_pose *p, const char **fallback)
{
    if (fallback) *fallback = kire_nn_session_fallback(p->lm);
    return kire_nn_backend_name(kire_nn_session_backend(p->lm));
}
const kire_nn_model *kire_pose_detector_model(const kire_pose *p) { return p->det_model; }

static float sigmoid(float v) { return 1.0f / (1.0f + expf(-v)); }

/* Runs the detector on the whole (letterboxed) frame; returns the landmark ROI in pixels. */
static kire_status detect(kire_pose *p, const kire_image *img, int *found, kire_rect *roi, kire_error *err)
{
    const float W = (float)img->width, H = (float)img->height;
    kire_rect whole = {W / 2, H / 2, W, H, 0};
    float pad[4];
    pose_pad_roi(&whole, pad);
    double t0 = (kire_clock_seconds() * 1e3);
    pose_crop(img, &whole, POSE_DET_SIZE, KIRE_BORDER_ZERO, 2.0f / 255.0f, -1.0f, p->scratch, kire_nn_input(p->det, 0));
    kire_status st = kire_nn_run(p->det, err);
    p->t_det_ms += (kire_clock_seconds() * 1e3) - t0;
    if (st) return st;
    /* MediaPipe takes the best cluster. Kire does too, except shortly after losing
     * someone: then the detection nearest where they were, so that with several
     * people in view the same one is followed. */
    pose_detection all[8], d;
    int n = pose_decode_detections(kire_nn_output(p->det, 0), kire_nn_output(p->det, 1), p->anchors,
                                   p->opts.min_detection_confidence, 0.3f, all, 8);
    *found = n > 0;
    if (!*found) return KIRE_OK;
    d = all[0];
    if (p->have_last_seen && p->now - p->last_seen_t <= 1.0 && n > 1 && !p->opts.static_image_mode) {
        double best = 0.6 * p->last_seen.w;
        for (int i = 0; i < n; i++) {
            float hx = (all[i].kp[0][0] - pad[0]) / (1.0f - pad[0] - pad[2]) * W;
            float hy = (all[i].kp[0][1] - pad[1]) / (1.0f - pad[1] - pad[3]) * H;
            double dist = hypot(hx - p->last_seen.cx, hy - p->last_seen.cy);
            if (dist < best) {
                best = dist;
                d = all[i];
            }
        }
    }
    /* Letterbox removal, then keypoint 0 (hip centre) and 1 (scale/rotation) in pixels. */
    float sx = 1.0f - pad[0] - pad[2], sy = 1.0f - pad[1] - pad[3];
    float x0 = (d.kp[0][0] - pad[0]) / sx * W, y0 = (d.kp[0][1] - pad[1]) / sy * H;
    float x1 = (d.kp[1][0] - pad[0]) / sx * W, y1 = (d.kp[1][1] - pad[1]) / sy * H;
    *roi = pose_roi_from_points(x0, y0, x1, y1, 1.25f);
    return KIRE_OK;
}

/* Heatmap refinement (kernel 7, min confidence 0.5) of one landmark, crop-normalised coords. */
static void refine(const float *heat, int k, float *x, float *y)
{
    int c0 = (int)(*x * POSE_HEATMAP), r0 = (int)(*y * POSE_HEATMAP);
    if (c0 < 0 || c0 >= POSE_HEATMAP || r0 < 0 || r0 >= POSE_HEATMAP) return;
    float sum = 0, sx = 0, sy = 0, mx = 0;
    for (int r = r0 - 3; r <= r0 + 3; r++) {
        if (r < 0 || r >= POSE_HEATMAP) continue;
        for (int c = c0 - 3; c <= c0 + 3; c++) {
            if (c < 0 || c >= POSE_HEATMAP) continue;
            float conf = sigmoid(heat[((size_t)r * POSE_HEATMAP + c) * POSE_LM_ALL + k]);
            sum += conf;
            sx += c * conf;
            sy += r * conf;
            if (conf > mx) mx = conf;
        }
    }
    if (mx >= 0.5f && sum > 0) {
        *x = sx / sum / POSE_HEATMAP;
        *y = sy / sum / POSE_HEATMAP;
    }
}

static kire_status segmentation(kire_pose *p, const kire_image *img, const kire_rect *roi, const float *logits, kire_error *err)
{
    int W = img->width, H = img->height;
    if (p->mask_w != W || p->mask_h != H || !p->mask) {
        free(p->mask);
        free(p->prev_mask);
        p->mask = malloc((size_t)W * H * sizeof(float));
        p->prev_mask = malloc((size_t)W * H * sizeof(float));
        p->mask_w = W;
        p->mask_h = H;
        p->have_prev_mask = 0;
        if (!p->mask || !p->prev_mask) {
            free(p->mask);
            free(p->prev_mask);
            p->mask = p->prev_mask = NULL;
            return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for a %dx%d segmentation mask", W, H);
        }
    }
    const int N = POSE_LM_SIZE;
    float c = cosf(roi->angle), s = sinf(roi->angle);
    for (int r = 0; r < H; r++) {
        for (int col = 0; col < W; col++) {
            float dx = col - roi->cx, dy = r - roi->cy;
            float u = (0.5f + (dx * c + dy * s) / roi->w) * N, v = (0.5f + (-dx * s + dy * c) / roi->h) * N;
            int x0 = (int)floorf(u), y0 = (int)floorf(v);
            float fx = u - x0, fy = v - y0, val = 0;
            for (int k = 0; k < 4; k++) {
                int xx = x0 + (k & 1), yy = y0 + (k >> 1);
                if (xx < 0 || yy < 0 || xx >= N || yy >= N) continue;
                float w = ((k & 1) ? fx : 1 - fx) * ((k >> 1) ? fy : 1 - fy);
                val += w * sigmoid(logits[(size_t)yy * N + xx]);
            }
            float *m = &p->mask[(size_t)r * W + col];
            if (p->opts.smooth_segmentation && !p->opts.static_image_mode && p->have_prev_mask) {
                float prev = p->prev_mask[(size_t)r * W + col];
                float t = val - 0.5f, q = t * t;
                float u2 = 1.0f - fminf(1.0f, q * (5.68842f + q * (-0.748699f + q * (-57.8051f + q * (291.309f + q * (-624.717f))))));
                val = val + (prev - val) * u2 * 0.7f;
            }
            *m = val;
        }
    }
    memcpy(p->prev_mask, p->mask, (size_t)W * H * sizeof(float));
    p->have_prev_mask = 1;
    return KIRE_OK;
}

/* Runs the landmark model on the crop in its input (timed); its pose flag in *flag. */
static kire_status run_model(kire_pose *p, float *flag, kire_error *err)
{
    double t0 = (kire_clock_seconds() * 1e3);
    kire_status st = kire_nn_run(p->lm, err);
    p->t_lm_ms += (kire_clock_seconds() * 1e3) - t0;
    *flag = st ? 0 : kire_nn_output(p->lm, p->out_flag)[0];
    return st;
}

/* Runs the landmark model on roi's square crop; its pose flag in *flag. */
static kire_status run_landmarks(kire_pose *p, const kire_image *img, const kire_rect *roi, float *flag, kire_error *err)
{
    kire_rect crop = *roi;
    float pad[4];
    pose_pad_roi(&crop, pad);
    pose_crop(img, &crop, POSE_LM_SIZE, KIRE_BORDER_REPLICATE, 1.0f / 255.0f, 0.0f, p->scratch, kire_nn_input(p->lm, 0));
    return run_model(p, flag, err);
}

/* Decodes the landmark model's outputs for roi; mirrored: the crop was
 * mirrored left to right before the run (x and the labels are mirrored back). */
static void decode_look(const kire_pose *p, const kire_rect *roi, int mirrored, float W, float H, pose_look *o)
{
    kire_rect crop = *roi;
    float pad[4];
    pose_pad_roi(&crop, pad);
    const float *raw = kire_nn_output(p->lm, p->out_lm), *heat = kire_nn_output(p->lm, p->out_heat);
    const float *wraw = kire_nn_output(p->lm, p->out_world);
    float c = cosf(roi->angle), s = sinf(roi->angle);
    float sxp = 1.0f - pad[0] - pad[2], syp = 1.0f - pad[1] - pad[3];
    for (int k = 0; k < POSE_LM_ALL; k++) {
        int src = mirrored ? pose_mirror_of(k) : k;
        const float *r = raw + 5 * src;
        float x = r[0] / POSE_LM_SIZE, y = r[1] / POSE_LM_SIZE, z = r[2] / POSE_LM_SIZE;
        refine(heat, src, &x, &y);
        if (mirrored) x = 1.0f - x;
        x = (x - pad[0]) / sxp;
        y = (y - pad[1]) / syp;
        z = z / sxp;
        float dx = x - 0.5f, dy = y - 0.5f;
        /* Projection with the (normalised) ROI: the ROI is square in pixels. */
        o->lm[k][0] = (c * dx - s * dy) * (roi->w / W) + roi->cx / W;
        o->lm[k][1] = (s * dx + c * dy) * (roi->h / H) + roi->cy / H;
        o->lm[k][2] = z * (roi->w / W);
        o->lm[k][3] = sigmoid(r[3]);
        o->lm[k][4] = sigmoid(r[4]);
        if (k >= KIRE_POSE_N) continue;
        float wx = wraw[3 * src] * (mirrored ? -1.0f : 1.0f), wy = wraw[3 * src + 1];
        o->world[k][0] = c * wx - s * wy;
        o->world[k][1] = s * wx + c * wy;
        o->world[k][2] = wraw[3 * src + 2];
    }
}

/* Mirrors the landmark model's input crop left to right, in place. */
static void mirror_input(kire_pose *p)
{
    float *t = kire_nn_input(p->lm, 0);
    for (int r = 0; r < POSE_LM_SIZE; r++)
        for (int c = 0; c < POSE_LM_SIZE / 2; c++)
            for (int ch = 0; ch < 3; ch++) {
                float *u = &t[((size_t)r * POSE_LM_SIZE + c) * 3 + ch];
                float *v = &t[((size_t)r * POSE_LM_SIZE + (POSE_LM_SIZE - 1 - c)) * 3 + ch];
                float tmp = *u;
                *u = *v, *v = tmp;
            }
}

/* The second look (kire_pose_opts.second_look): the landmark model run
 * again on the mirrored crop, or on the detector's crop where the detector
 * finds the same person (centre within a quarter of the crop, size within
 * 0.7-1.4x) and the tracker's crop was not the detector's already. *have: 0
 * where there is none this frame. */
static kire_status second_look(kire_pose *p, const kire_image *img, const kire_rect *roi, int tracked, float W, float H,
                               pose_look *b, int *have, kire_error *err)
{
    *have = 0;
    float flag;
    kire_status st;
    if (p->opts.second_look == KIRE_POSE_LOOK_MIRROR) {
        mirror_input(p);
        if ((st = run_model(p, &flag, err))) return st;
        if (flag > p->opts.min_tracking_confidence) decode_look(p, roi, 1, W, H, b), *have = 1;
        return KIRE_OK;
    }
    if (p->opts.second_look != KIRE_POSE_LOOK_DETECTOR || !tracked) return KIRE_OK;
    int found;
    kire_rect d;
    if ((st = detect(p, img, &found, &d, err)) || !found) return st;
    double ratio = d.w / roi->w;
    if (hypot(d.cx - roi->cx, d.cy - roi->cy) > 0.25 * roi->w || ratio < 0.7 || ratio > 1.4) return KIRE_OK;
    if ((st = run_landmarks(p, img, &d, &flag, err))) return st;
    if (flag > p->opts.min_tracking_confidence) decode_look(p, &d, 0, W, H, b), *have = 1;
    return KIRE_OK;
}

static void lost(kire_pose *p)
{
    /* Image and aux coordinate filters reset on an empty frame; world and
     * visibility smoothers keep their state (MediaPipe only calls them on
     * frames with landmarks). */
    p->have_prev_roi = 0;
    p->have_prev_mask = 0;
    for (int i = 0; i < KIRE_POSE_N * 3; i++) pose_one_euro_init(&p->f_img[i], 0.05, 80.0, 1.0);
    for (int i = 0; i < 6; i++) pose_one_euro_init(&p->f_aux[i], 0.01, 10.0, 1.0);
}

kire_status kire_pose_process(kire_pose *p, const kire_image *img, double t, kire_pose_result *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    p->t_det_ms = p->t_lm_ms = 0;
    if (!img || !img->data || img->width <= 0 || img->height <= 0)
        return kire_error_set(err, KIRE_ERR_ARG, "empty image");
    const float W = (float)img->width, H = (float)img->height;
    kire_status st;
    kire_rect roi;
    p->now = t;
    int use_prev = p->have_prev_roi && !p->opts.static_image_mode;
    if (use_prev) {
        roi = p->prev_roi;
    } else {
        int found;
        if ((st = detect(p, img, &found, &roi, err))) return st;
        out->detector_ran = 1;
        if (!found) {
            lost(p);
            return KIRE_OK;
        }
    }
    /* Landmark model on the rotated square crop, range [0, 1], border replicate. */
    float flag;
    if ((st = run_landmarks(p, img, &roi, &flag, err))) return st;
    out->score = flag;
    out->roi = roi;
    if (!(flag > p->opts.min_tracking_confidence)) {
        lost(p);
        return KIRE_OK;
    }
    pose_look one, two;
    decode_look(p, &roi, 0, W, H, &one);
    /* The mask from this run's outputs, before a second look overwrites them. */
    if (p->opts.enable_segmentation && (st = segmentation(p, img, &roi, kire_nn_output(p->lm, p->out_seg), err))) return st;
    int have_two = 0;
    if ((st = second_look(p, img, &roi, use_prev, W, H, &two, &have_two, err))) return st;
    if (p->opts.second_look == KIRE_POSE_LOOK_DETECTOR && use_prev) out->detector_ran = 1;
    if (have_two) pose_combine_looks(&one, &two, W, H);
    float (*lm)[5] = one.lm; /* image-normalised x, y, z, visibility, presence */
    /* Object scale for the filters: the un-scaled alignment rect of the raw aux landmarks. */
    float ax = (lm[34][0] - lm[33][0]) * W, ay = (lm[34][1] - lm[33][1]) * H;
    float object_scale = 2.0f * sqrtf(ax * ax + ay * ay);
    double tt = t + 1.0; /* filters need strictly positive, increasing times */
    int smooth = p->opts.smooth_landmarks && !p->opts.static_image_mode;
    int scale_ok = object_scale >= 1e-6f;
    for (int k = 0; k < KIRE_POSE_N; k++) {
        float px = lm[k][0] * W, py = lm[k][1] * H, pz = lm[k][2] * W;
        float vis = lm[k][3];
        if (smooth) {
            vis = pose_lowpass_apply(&p->v_img[k], 0.1f, vis);
            if (scale_ok) {
                px = (float)pose_one_euro_apply(&p->f_img[3 * k], tt, 1.0 / object_scale, px);
                py = (float)pose_one_euro_apply(&p->f_img[3 * k + 1], tt, 1.0 / object_scale, py);
                pz = (float)pose_one_euro_apply(&p->f_img[3 * k + 2], tt, 1.0 / object_scale, pz);
            }
        }
        out->image[k][0] = px;
        out->image[k][1] = py;
        out->image[k][2] = pz;
        out->image[k][3] = vis;
        out->image[k][4] = lm[k][4];
        /* World landmarks (rotated by the ROI angle about the camera axis). */
        float rx = one.world[k][0], ry = one.world[k][1], wz = one.world[k][2];
        if (smooth) {
            rx = (float)pose_one_euro_apply(&p->f_world[3 * k], tt, 1.0, rx);
            ry = (float)pose_one_euro_apply(&p->f_world[3 * k + 1], tt, 1.0, ry);
            wz = (float)pose_one_euro_apply(&p->f_world[3 * k + 2], tt, 1.0, wz);
            pose_lowpass_apply(&p->v_world[k], 0.1f, lm[k][3]);
        }
        out->world[k][0] = rx;
        out->world[k][1] = ry;
        out->world[k][2] = wz;
    }
    /* Aux landmarks are always smoothed (0.01 / 10 / 1); they steer the next ROI. */
    float aux[2][2];
    for (int a = 0; a < 2; a++) {
        float px = lm[33 + a][0] * W, py = lm[33 + a][1] * H, pz = lm[33 + a][2] * W;
        pose_lowpass_apply(&p->v_aux[a], 0.1f, lm[33 + a][3]);
        if (scale_ok) {
            px = (float)pose_one_euro_apply(&p->f_aux[3 * a], tt, 1.0 / object_scale, px);
            py = (float)pose_one_euro_apply(&p->f_aux[3 * a + 1], tt, 1.0 / object_scale, py);
            (void)pose_one_euro_apply(&p->f_aux[3 * a + 2], tt, 1.0 / object_scale, pz);
        }
        aux[a][0] = px;
        aux[a][1] = py;
    }
    p->prev_roi = pose_roi_from_points(aux[0][0], aux[0][1], aux[1][0], aux[1][1], 1.25f);
    p->have_prev_roi = 1;
    p->have_last_seen = 1;
    p->last_seen = roi;
    p->last_seen_t = t;
    if (p->opts.enable_segmentation) out->mask = p->mask;
    out->present = 1;
    return KIRE_OK;
}
