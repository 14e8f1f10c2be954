/*
 * convert.c — `kire convert`: the stages in order (track, fit, write), each
 * output held in a temporary file until every stage has succeeded.
 */
#include "kire/clock.h"
#include "kire/convert.h"
#include "kire/bvh.h"
#include "kire/io.h"
#include "kire/mmd.h"
#include "kire/video.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

void kire_convert_opts_default(kire_convert_opts *o)
{
    memset(o, 0, sizeof *o);
    kire_track_opts_default(&o->track);
    /* Two looks a frame (the tracker's crop and the detector's): steadier, fewer swaps (README, "Two looks"). */
    o->track.pose.second_look = KIRE_POSE_LOOK_DETECTOR;
    kire_fit_opts_default(&o->fit);
    kire_emphasis_opts_default(&o->emphasis);
    o->bvh_unit = 0.01;
}


void kire_draw_skeleton(kire_image *img, const kire_motion *m, const float *wp, const float *ep, int k,
                        const kire_fit_info *fit)
{
    const int J = m->skel.n_joints;
    static const uint8_t left[3] = {255, 140, 0}, right[3] = {0, 170, 255}, mid_c[3] = {240, 240, 240};
    float scale = (float)(img->height / 240.0);
    kire_camera cam;
    kire_fit_camera_at(fit, fit->start_time + k * m->frame_time, &cam);
    for (int j = 0; j < J; j++) {
        int p = m->skel.parent[j];
        const char *nm = m->skel.name[j];
        const uint8_t *c = strstr(nm, "Left") ? left : strstr(nm, "Right") ? right : mid_c;
        float a[2], b[2];
        if (!kire_camera_project(&cam, &wp[((size_t)k * J + j) * 3], b)) continue; /* behind the camera */
        if (p >= 0 && kire_camera_project(&cam, &wp[((size_t)k * J + p) * 3], a))
            kire_draw_line(img, a[0], a[1], b[0], b[1], 2.5f * scale, c);
        if (m->skel.has_end[j] && kire_camera_project(&cam, &ep[((size_t)k * J + j) * 3], a))
            kire_draw_line(img, b[0], b[1], a[0], a[1], 2.0f * scale, c);
        kire_draw_disc(img, b[0], b[1], 3.0f * scale, c);
    }
}

/* The video with the fitted skeleton drawn on it (and, from the silhouette estimator, its features). */
static kire_status write_overlay(const char *input, const char *path, int overwrite, const kire_convert_opts *o,
                                 const kire_motion *m, const kire_fit_info *fit, const kire_silhouette_track *sil,
                                 kire_video_writer **out, kire_error *err)
{
    *out = NULL;
    kire_video *v;
    kire_status st = kire_video_open(input, &v, err);
    if (st) return st;
    const kire_video_info *info = kire_video_get_info(v);
    const int J = m->skel.n_joints;
    size_t nfj = (size_t)m->n_frames * J;
    float *wp = malloc(nfj * 3 * sizeof(float)), *wr = malloc(nfj * 4 * sizeof(float)), *ep = malloc(nfj * 3 * sizeof(float));
    kire_video_writer *w = NULL;
    if (!wp || !wr || !ep) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto done;
    }
    kire_motion_fk(m, wp, wr);
    kire_motion_fk_ends(m, wp, wr, ep);
    double fps = info->fps > 0 && info->fps < 240 ? info->fps : 1.0 / m->frame_time;
    if ((st = kire_video_writer_open(path, info->width, info->height, fps, overwrite, &w, err))) goto done;
    if (o->track.start > 0 && (st = kire_video_seek(v, o->track.start, err))) goto done;
    kire_image canvas = {0, 0, 0, NULL};
    double t0 = kire_clock_seconds();
    for (int64_t i = 0;; i++) {
        const kire_image *f;
        double t;
        int got;
        if ((st = kire_video_next(v, &f, &t, &got, err))) break;
        if (!got || (o->track.end > 0 && t >= o->track.end)) break;
        if (!canvas.data && (st = kire_image_alloc(&canvas, f->width, f->height, err))) break;
        for (int r = 0; r < f->height; r++)
            memcpy(canvas.data + (size_t)r * canvas.stride, f->data + (size_t)r * f->stride, (size_t)f->width * 3);
        if (sil) kire_draw_silhouette(&canvas, kire_silhouette_track_at(sil, t), 1);
        int k = (int)lround((t - fit->start_time) / m->frame_time);
        if (k >= 0 && k < m->n_frames) kire_draw_skeleton(&canvas, m, wp, ep, k, fit);
        if ((st = kire_video_writer_frame(w, &canvas, err))) break;
        if (o->track.progress) {
            kire_progress p = {"overlay", i + 1, info->frame_estimate, kire_clock_seconds() - t0, t};
            if (o->track.progress(o->track.progress_user, &p)) {
                st = kire_error_set(err, KIRE_ERR_INTERRUPTED, "interrupted while writing the overlay; nothing was written");
                break;
            }
        }
    }
    kire_image_free(&canvas);
done:
    free(wp);
    free(wr);
    free(ep);
    kire_video_close(v);
    if (st) kire_video_writer_abort(w);
    else *out = w;
    return st;
}

/* How well the fitted skeleton, seen through the fit's camera, lies on the image landmarks: the mean
 * pixel distance of the limb joints (for the hips, the skeleton's hip points: kire_fit_hip_points) from
 * their landmarks (*px_out; NaN when no frame has both). Left and
 * right are taken as labelled or swapped, arms and legs each, whichever lies closer: the whole-clip
 * solve puts back the sides BlazePose swaps (a person facing the camera labelled as facing away), and a
 * skeleton on the picture with its sides right is on the picture. */
static kire_status reprojection_error(const kire_motion *m, const kire_landmarks *lm, const kire_fit_info *fit, double *px_out,
                                      kire_error *err)
{
    /* Left and right of each limb joint: landmark, joint; arms (shoulder, elbow, wrist), then legs. */
    static const int sides[6][2][2] = {
        {{KIRE_LM_LEFT_SHOULDER, KIRE_J_LARM}, {KIRE_LM_RIGHT_SHOULDER, KIRE_J_RARM}},
        {{KIRE_LM_LEFT_ELBOW, KIRE_J_LFOREARM}, {KIRE_LM_RIGHT_ELBOW, KIRE_J_RFOREARM}},
        {{KIRE_LM_LEFT_WRIST, KIRE_J_LHAND}, {KIRE_LM_RIGHT_WRIST, KIRE_J_RHAND}},
        {{KIRE_LM_LEFT_HIP, KIRE_J_LUPLEG}, {KIRE_LM_RIGHT_HIP, KIRE_J_RUPLEG}},
        {{KIRE_LM_LEFT_KNEE, KIRE_J_LLEG}, {KIRE_LM_RIGHT_KNEE, KIRE_J_RLEG}},
        {{KIRE_LM_LEFT_ANKLE, KIRE_J_LFOOT}, {KIRE_LM_RIGHT_ANKLE, KIRE_J_RFOOT}}};
    const int J = m->skel.n_joints;
    *px_out = NAN;
    if (J != KIRE_J_COUNT) return kire_error_set(err, KIRE_ERR_ARG, "reprojection needs Kire's skeleton");
    float *wp = malloc((size_t)m->n_frames * J * 3 * sizeof(float));
    if (!wp || kire_motion_fk(m, wp, NULL)) {
        free(wp);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory measuring the reprojection");
    }
    double sum = 0;
    long n = 0;
    int f = 0;
    for (int k = 0; k < m->n_frames; k++) {
        double t = fit->start_time + k * m->frame_time;
        while (f + 1 < lm->n_frames && fabs(lm->time[f + 1] - t) <= fabs(lm->time[f] - t)) f++;
        if (!lm->present[f] || fabs(lm->time[f] - t) > 0.5 * m->frame_time + 1e-6) continue;
        kire_camera cam;
        kire_fit_camera_at(fit, t, &cam);
        float hips[2][3]; /* the skeleton's hip joints lie inside BlazePose's hip points: these are its hip points */
        kire_fit_hip_points(&wp[(size_t)k * J * 3], hips);
        for (int g = 0; g < 2; g++) { /* arms, legs */
            double e[2] = {0, 0};     /* labelled, swapped */
            int used = 0;
            for (int p = 3 * g; p < 3 * g + 3; p++) {
                float px[2][2];
                const float *at[2] = {&wp[((size_t)k * J + sides[p][0][1]) * 3], &wp[((size_t)k * J + sides[p][1][1]) * 3]};
                if (p == 3) at[0] = hips[0], at[1] = hips[1];
                if (!kire_camera_project(&cam, at[0], px[0]) || !kire_camera_project(&cam, at[1], px[1])) continue;
                for (int s = 0; s < 2; s++)
                    for (int side = 0; side < 2; side++) {
                        const float *l = &lm->image[((size_t)f * KIRE_POSE_N + sides[p][side ^ s][0]) * 5];
                        e[s] += hypot(px[side][0] - l[0], px[side][1] - l[1]);
                    }
                used += 2;
            }
            sum += fmin(e[0], e[1]);
            n += used;
        }
    }
    free(wp);
    *px_out = n ? sum / n : NAN;
    return KIRE_OK;
}

kire_status kire_motion_from_video(const char *input, const kire_track_opts *track, const kire_fit_opts *fit,
                                   kire_motion *out, kire_fit_info *info, kire_track_summary *sum, kire_error *err)
{
    kire_landmarks lm;
    memset(&lm, 0, sizeof lm);
    kire_track_summary s;
    kire_track_opts to = *track;
    if (!fit || fit->solver == KIRE_FIT_CLIP) to.pose.smooth_landmarks = 0;
    kire_status st = kire_track_video(input, &to, &lm, &s, err);
    if (!st) {
        st = kire_fit_motion(&lm, fit, out, info, err);
        if (st == KIRE_ERR_NO_PERSON) kire_error_prefix(err, "%s", input);
    }
    kire_landmarks_free(&lm);
    if (sum) *sum = s;
    return st;
}

static int has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n > e && !strcasecmp(path + n - e, ext);
}

/* The output's format: from its extension (.bvh or .vmd), or the one
 * o->format names, which a .bvh or .vmd name must then agree with. Any
 * other name without o->format is refused before any work. */
static kire_status out_format(const kire_convert_opts *o, const char *out, int *format, kire_error *err)
{
    int by_name = has_ext(out, ".vmd") ? KIRE_FORMAT_VMD : has_ext(out, ".bvh") ? KIRE_FORMAT_BVH : 0;
    *format = o->format ? o->format : by_name;
    if (!*format)
        return kire_error_set(err, KIRE_ERR_ARG, "output %s: Kire writes .bvh and .vmd files; name it OUT.bvh or OUT.vmd", out);
    if (by_name && by_name != *format)
        return kire_error_set(err, KIRE_ERR_ARG, "output %s is named as %s but the format asked for is %s: make them agree", out,
                              by_name == KIRE_FORMAT_VMD ? "VMD" : "BVH", *format == KIRE_FORMAT_VMD ? "VMD" : "BVH");
    return KIRE_OK;
}

/* The target model, read before any long work (NULL path: the built-in one). */
static kire_status load_model(const kire_convert_opts *o, int format, kire_mmd_model *model, int *have, kire_error *err)
{
    *have = 0;
    if (format != KIRE_FORMAT_VMD || !o->mmd_model) return KIRE_OK;
    kire_status st = kire_mmd_model_read(o->mmd_model, model, err);
    if (!st) *have = 1;
    return st;
}

/* The motion into the open output, as BVH or as VMD keys on the model (keyframes at
 * the control points of rep when the options ask for them). */
static kire_status write_output(FILE *f, const kire_motion *m, const kire_convert_opts *o, int format,
                                const kire_mmd_model *model, const kire_emphasis_report *rep, kire_convert_summary *s,
                                kire_error *err)
{
    s->format = format;
    if (format != KIRE_FORMAT_VMD) return kire_bvh_write_stream(f, m, o->bvh_unit > 0 ? o->bvh_unit : 0.01, err);
    kire_vmd v;
    kire_status st = kire_mmd_from_motion(m, model, &o->mmd, &v, &s->mmd, err);
    if (st) return st;
    if (o->vmd_keys == KIRE_VMD_KEYS_BLOCKS && rep)
        st = kire_mmd_keyframes(model, rep, s->mmd.scale, &v, &s->vmd_every_frame_keys, &s->vmd_key_error_m, err);
    s->vmd_keys = v.n_bone_keys;
    if (!st) st = kire_vmd_write_stream(f, &v, err);
    kire_vmd_free(&v);
    return st;
}

/* Emphasis (or, for keyframes alone, segmentation at strength 0) with its report. */
/* Emphasis (when asked), then penetration prevention (on by default, with
 * or without emphasis: the estimate too can put a hand in the chest). */
static kire_status emphasize_for_output(kire_motion *m, const kire_convert_opts *o, int format, kire_emphasis_report *rep,
                                        int *have_rep, kire_convert_summary *sum, kire_error *err)
{
    *have_rep = 0;
    int keys = format == KIRE_FORMAT_VMD && o->vmd_keys == KIRE_VMD_KEYS_BLOCKS;
    if (!o->emphasize && !keys && !o->emphasis.penetration) return KIRE_OK;
    kire_emphasis_opts e = o->emphasis;
    if (!o->emphasize) e.strength = 0, e.hold = 0, e.cartoon = 0, e.step = 1;
    kire_motion em;
    kire_emphasis_report r;
    kire_status st = kire_emphasize(m, &e, &em, &r, err);
    if (st) return st;
    kire_motion_free(m);
    *m = em;
    if ((sum->penetration = r.have_penetration)) {
        const kire_penetration_report *p = &r.penetration;
        sum->pen_frames_before = p->frames_in_before;
        sum->pen_frames_after = p->frames_in_after;
        sum->pen_frames_changed = p->frames_changed;
        sum->pen_max_before_m = p->max_depth_before_m;
        sum->pen_max_after_m = p->max_depth_after_m;
    }
    if (keys) *rep = r;
    else kire_emphasis_report_free(&r);
    *have_rep = keys;
    return KIRE_OK;
}

/* The stages after the fit, on m (changed): in place, emphasis and penetration, then the
 * output written into its temporary af (committed by the caller). */
static kire_status finish_motion(kire_motion *m, const kire_convert_opts *o, int format, const kire_mmd_model *model,
                                 const char *out, kire_atomic_file *af, kire_convert_summary *s, kire_error *err)
{
    if (o->in_place)
        for (int k = 0; k < m->n_frames; k++) {
            m->local_pos[(size_t)k * m->skel.n_joints * 3] = 0;
            m->local_pos[(size_t)k * m->skel.n_joints * 3 + 2] = 0;
        }
    kire_emphasis_report rep;
    int have_rep = 0;
    kire_status st = emphasize_for_output(m, o, format, &rep, &have_rep, s, err);
    if (!st && !(st = kire_atomic_open(af, out, o->overwrite, err)))
        st = write_output(af->f, m, o, format, model, have_rep ? &rep : NULL, s, err);
    if (have_rep) kire_emphasis_report_free(&rep);
    return st;
}

kire_status kire_convert_motion(const kire_motion *fitted, const char *out, const kire_convert_opts *opts,
                                kire_convert_summary *sum, kire_error *err)
{
    kire_convert_opts o;
    if (opts) o = *opts;
    else kire_convert_opts_default(&o);
    kire_convert_summary s;
    memset(&s, 0, sizeof s);
    double t0 = kire_clock_seconds();
    int format = 0, have_model = 0;
    kire_mmd_model model;
    kire_motion m;
    memset(&m, 0, sizeof m);
    kire_atomic_file af;
    memset(&af, 0, sizeof af);
    kire_status st = kire_output_check(out, o.overwrite, err);
    if (!st) st = out_format(&o, out, &format, err);
    if (!st) st = load_model(&o, format, &model, &have_model, err);
    if (!st) st = kire_motion_copy(&m, fitted, err);
    /* VMD is written from Kire's skeleton: any other is retargeted first. */
    int kire_skel = 1;
    for (int j = 0; !st && j < KIRE_J_COUNT; j++) kire_skel &= kire_skeleton_find(&m.skel, kire_joint_names[j]) >= 0;
    if (!st && format == KIRE_FORMAT_VMD && !kire_skel) {
        kire_motion k;
        if (!(st = kire_fit_retarget(&m, &k, err))) {
            kire_motion_free(&m);
            m = k;
        }
    }
    if (!st) st = finish_motion(&m, &o, format, have_model ? &model : NULL, out, &af, &s, err);
    if (!st) st = kire_atomic_commit(&af, err);
    else kire_atomic_abort(&af);
    s.out_frames = m.n_frames;
    s.fps = m.frame_time > 0 ? 1.0 / m.frame_time : 0;
    s.seconds = kire_clock_seconds() - t0;
    if (sum) *sum = s;
    kire_motion_free(&m);
    if (have_model) kire_mmd_model_free(&model);
    return st;
}

kire_status kire_convert_bvh(const char *input, const char *out, const kire_convert_opts *opts, kire_convert_summary *sum,
                             kire_error *err)
{
    kire_convert_opts o;
    if (opts) o = *opts;
    else kire_convert_opts_default(&o);
    int format;
    kire_motion m;
    memset(&m, 0, sizeof m);
    /* A bad output is refused before the input is read. */
    kire_status st = kire_output_check(out, o.overwrite, err);
    if (!st) st = out_format(&o, out, &format, err);
    if (!st) st = kire_bvh_read(input, NULL, &m, err);
    if (!st) st = kire_convert_motion(&m, out, &o, sum, err);
    kire_motion_free(&m);
    return st;
}

kire_status kire_convert(const char *input, const char *bvh_out, const kire_convert_opts *opts,
                         kire_convert_summary *sum, kire_error *err)
{
    kire_convert_opts o;
    if (opts) o = *opts;
    else kire_convert_opts_default(&o);
    if (!o.landmarks_out) o.landmarks_out = o.track.landmarks_out; /* either field names the landmark JSON */
    kire_convert_summary s;
    memset(&s, 0, sizeof s);
    double t_start = kire_clock_seconds();
    kire_status st;
    /* Refuse bad outputs (and a bad model) before spending time on the video. */
    if ((st = kire_output_check(bvh_out, o.overwrite, err))) return st;
    if (o.landmarks_out && (st = kire_output_check(o.landmarks_out, o.overwrite, err))) return st;
    if (o.overlay_out && ((st = kire_output_check(o.overlay_out, o.overwrite, err)) ||
                          (st = kire_video_writer_check(o.overlay_out, err))))
        return st;
    int format = 0, have_model = 0;
    if ((st = out_format(&o, bvh_out, &format, err))) return st;
    kire_mmd_model model;
    if ((st = load_model(&o, format, &model, &have_model, err))) return st;

    kire_landmarks lm;
    memset(&lm, 0, sizeof lm);
    kire_motion m;
    memset(&m, 0, sizeof m);
    kire_atomic_file bvh;
    memset(&bvh, 0, sizeof bvh);
    kire_video_writer *overlay = NULL;
    kire_silhouette_track sil;
    memset(&sil, 0, sizeof sil);
    /* Every output goes into one batch: placed together at the end, or none. */
    kire_output_batch_begin();
    kire_track_opts to = o.track;
    /* The whole-clip solve smooths without lag: the tracker's one-euro filter would only blunt fast moves. */
    if (o.fit.solver == KIRE_FIT_CLIP) to.pose.smooth_landmarks = 0;
    to.landmarks_out = o.landmarks_out;
    to.overwrite = o.overwrite;
    const int draw_sil = o.overlay_out && to.estimator == KIRE_ESTIMATOR_SILHOUETTE;
    if (draw_sil && !to.silhouette_out) to.silhouette_out = &sil;
    if ((st = kire_track_video(input, &to, &lm, &s.track, err))) goto fail;
    if ((st = kire_fit_motion(&lm, &o.fit, &m, &s.fit, err))) {
        if (st == KIRE_ERR_NO_PERSON) kire_error_prefix(err, "%s", input);
        goto fail;
    }
    if ((st = reprojection_error(&m, &lm, &s.fit, &s.reproj_px, err))) goto fail;
    if (o.overlay_out && (st = write_overlay(input, o.overlay_out, o.overwrite, &o, &m, &s.fit,
                                                  draw_sil ? to.silhouette_out : NULL, &overlay, err))) goto fail;
    if ((st = finish_motion(&m, &o, format, have_model ? &model : NULL, bvh_out, &bvh, &s, err))) goto fail;
    /* Everything succeeded: commit the outputs, all of them or none. */
    if ((st = kire_atomic_commit(&bvh, err))) goto fail;
    if (overlay) {
        st = kire_video_writer_close(overlay, err);
        overlay = NULL;
        if (st) goto fail;
    }
    if ((st = kire_output_batch_commit(err))) goto fail_placed;
    s.out_frames = m.n_frames;
    s.fps = 1.0 / m.frame_time;
    s.seconds = kire_clock_seconds() - t_start;
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    kire_silhouette_track_free(&sil);
    if (have_model) kire_mmd_model_free(&model);
    if (sum) *sum = s;
    return KIRE_OK;
fail:
    kire_atomic_abort(&bvh);
    kire_video_writer_abort(overlay);
    kire_output_batch_abort();
fail_placed:
    kire_motion_free(&m);
    kire_landmarks_free(&lm);
    kire_silhouette_track_free(&sil);
    if (have_model) kire_mmd_model_free(&model);
    if (sum) *sum = s;
    return st;
}
