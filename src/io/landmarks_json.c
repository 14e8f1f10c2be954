/*
 * landmarks_json.c — Kire's landmark file (JSON), written frame by frame and
 * read back into kire_landmarks. Schema in README ("Landmark files").
 */
#include "kire/json.h"
#include "kire/landmarks.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const kire_landmark_names[KIRE_POSE_N] = {
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye", "right_eye_outer",
    "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow", "left_wrist", "right_wrist", "left_pinky", "right_pinky", "left_index", "right_index",
    "left_thumb", "right_thumb", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
    "left_heel", "right_heel", "left_foot_index", "right_foot_index"};

kire_status kire_landmarks_append(kire_landmarks *lm, double t, const kire_pose_result *r, kire_error *err)
{
    if (lm->n_frames == lm->capacity) {
        int cap = lm->capacity ? lm->capacity * 2 : 256;
        double *tm = realloc(lm->time, (size_t)cap * sizeof *tm);
        if (tm) lm->time = tm;
        uint8_t *pr = realloc(lm->present, (size_t)cap);
        if (pr) lm->present = pr;
        float *im = realloc(lm->image, (size_t)cap * KIRE_POSE_N * 5 * sizeof(float));
        if (im) lm->image = im;
        float *wo = realloc(lm->world, (size_t)cap * KIRE_POSE_N * 3 * sizeof(float));
        if (wo) lm->world = wo;
        if (!tm || !pr || !im || !wo) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for landmarks");
        lm->capacity = cap;
    }
    int f = lm->n_frames++;
    lm->time[f] = t;
    lm->present[f] = (uint8_t)(r && r->present);
    float *im = lm->image + (size_t)f * KIRE_POSE_N * 5, *wo = lm->world + (size_t)f * KIRE_POSE_N * 3;
    if (r && r->present) {
        memcpy(im, r->image, sizeof r->image);
        memcpy(wo, r->world, sizeof r->world);
    } else {
        memset(im, 0, KIRE_POSE_N * 5 * sizeof(float));
        memset(wo, 0, KIRE_POSE_N * 3 * sizeof(float));
    }
    return KIRE_OK;
}

void kire_landmarks_free(kire_landmarks *lm)
{
    if (!lm) return;
    free(lm->time);
    free(lm->present);
    free(lm->image);
    free(lm->world);
    memset(lm, 0, sizeof *lm);
}


kire_status kire_landmarks_writer_open(kire_landmarks_writer *w, const char *path, const kire_landmarks_meta *meta,
                                       int overwrite, kire_error *err)
{
    w->frames = 0;
    kire_status st = kire_atomic_open(&w->file, path, overwrite, err);
    if (st) return st;
    FILE *f = w->file.f;
    fprintf(f, "{\n\"format\": \"kire-landmarks\",\n\"version\": 1,\n\"source\": ");
    kire_json_write_string(f, meta->source ? meta->source : "");
    fprintf(f, ",\n\"model\": ");
    kire_json_write_string(f, meta->model ? meta->model : "");
    fprintf(f, ",\n\"width\": %d,\n\"height\": %d,\n\"fps\": %.6g,\n", meta->width, meta->height, meta->fps);
    fprintf(f, "\"image_units\": \"pixels (x right, y down; z relative to the hips, in x's scale)\",\n");
    fprintf(f, "\"world_units\": \"metres (origin at the hip centre; x right, y down, z away from the camera)\",\n");
    fprintf(f, "\"landmark_names\": [");
    for (int k = 0; k < KIRE_POSE_N; k++) {
        if (k) fputs(", ", f);
        kire_json_write_string(f, kire_landmark_names[k]);
    }
    fprintf(f, "],\n\"frames\": [");
    return KIRE_OK;
}

kire_status kire_landmarks_writer_frame(kire_landmarks_writer *w, double t, const kire_pose_result *r,
                                        kire_error *err)
{
    FILE *f = w->file.f;
    fprintf(f, "%s\n{\"frame\": %lld, \"time\": %.6f, \"present\": %s", w->frames ? "," : "", (long long)w->frames, t,
            r && r->present ? "true" : "false");
    if (r && r->present) {
        fputs(",\n \"image\": [", f);
        for (int k = 0; k < KIRE_POSE_N; k++)
            fprintf(f, "%s[%.3f, %.3f, %.3f, %.4f, %.4f]", k ? ", " : "", r->image[k][0], r->image[k][1],
                    r->image[k][2], r->image[k][3], r->image[k][4]);
        fputs("],\n \"world\": [", f);
        for (int k = 0; k < KIRE_POSE_N; k++)
            fprintf(f, "%s[%.5f, %.5f, %.5f]", k ? ", " : "", r->world[k][0], r->world[k][1], r->world[k][2]);
        fputc(']', f);
    }
    fputc('}', f);
    w->frames++;
    if (ferror(f)) return kire_error_set(err, KIRE_ERR_IO, "cannot write %s (disk full?)", w->file.path);
    return KIRE_OK;
}

kire_status kire_landmarks_writer_commit(kire_landmarks_writer *w, kire_error *err)
{
    fputs("\n]\n}\n", w->file.f);
    return kire_atomic_commit(&w->file, err);
}

void kire_landmarks_writer_abort(kire_landmarks_writer *w) { kire_atomic_abort(&w->file); }

static int read_vec(const kire_json *a, float *dst, int n)
{
    if (!a || a->type != KIRE_JSON_ARRAY || (int)a->n < n) return 0;
    for (int i = 0; i < n; i++) {
        if (a->child[i].type != KIRE_JSON_NUMBER) return 0;
        dst[i] = (float)a->child[i].number;
    }
    return 1;
}

kire_status kire_landmarks_read_json(const char *path, kire_landmarks *lm, kire_error *err)
{
    memset(lm, 0, sizeof *lm);
    kire_json *j;
    kire_status st = kire_json_load(path, &j, err);
    if (st) return st;
    const kire_json *frames = kire_json_get(j, "frames");
    if (!frames || frames->type != KIRE_JSON_ARRAY) {
        kire_json_free(j);
        return kire_error_set(err, KIRE_ERR_FORMAT, "%s is not a Kire landmark file (no \"frames\" array)", path);
    }
    lm->width = (int)kire_json_num(kire_json_get(j, "width"), 0);
    lm->height = (int)kire_json_num(kire_json_get(j, "height"), 0);
    lm->fps = kire_json_num(kire_json_get(j, "fps"), 30);
    if (!(lm->fps > 0)) lm->fps = 30; /* a still image's file: the tracker's own rate for it */
    for (size_t i = 0; i < frames->n && !st; i++) {
        const kire_json *fr = &frames->child[i];
        kire_pose_result r;
        memset(&r, 0, sizeof r);
        const kire_json *pres = kire_json_get(fr, "present");
        r.present = pres && pres->type == KIRE_JSON_BOOL && pres->number != 0;
        double t = kire_json_num(kire_json_get(fr, "time"), (double)i / (lm->fps > 0 ? lm->fps : 30));
        if (r.present) {
            const kire_json *im = kire_json_get(fr, "image"), *wo = kire_json_get(fr, "world");
            int ok = im && wo && im->type == KIRE_JSON_ARRAY && wo->type == KIRE_JSON_ARRAY && im->n == KIRE_POSE_N &&
                     wo->n == KIRE_POSE_N;
            for (int k = 0; ok && k < KIRE_POSE_N; k++)
                ok = read_vec(&im->child[k], r.image[k], 5) && read_vec(&wo->child[k], r.world[k], 3);
            if (!ok) {
                st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: frame %zu has malformed landmarks (need 33 x 5 image, 33 x 3 world)",
                                    path, i);
                break;
            }
        }
        st = kire_landmarks_append(lm, t, &r, err);
    }
    kire_json_free(j);
    if (st) kire_landmarks_free(lm);
    return st;
}
