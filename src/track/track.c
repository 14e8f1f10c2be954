/*
 * track.c — the tracking stage: decode a video frame by frame, run the pose
 * tracker on each, hand every result to the caller, report progress.
 */
#include "kire/clock.h"
#include "kire/landmarks.h"
#include "kire/silhouette.h"
#include "kire/video.h"

#include <stdio.h>
#include <string.h>

void kire_track_opts_default(kire_track_opts *o)
{
    memset(o, 0, sizeof *o);
    kire_pose_opts_default(&o->pose);
}


/* The pose model and/or the silhouette estimator: BlazePose alone, BlazePose with segmentation under
 * the silhouette from its mask, or the silhouette from the background with no model at all. */
static kire_status open_estimators(const char *path, kire_track_opts *o, const kire_video_info *info, kire_pose **pose,
                                   kire_sil_estimator **sil, kire_track_summary *s, kire_error *err)
{
    const int silhouette = o->estimator == KIRE_ESTIMATOR_SILHOUETTE;
    kire_status st;
    if (silhouette && (st = kire_sil_estimator_create(path, o, info, sil, err))) return st;
    if (silhouette && o->silhouette == KIRE_SILHOUETTE_BACKGROUND) {
        s->backend = "none";
        return KIRE_OK;
    }
    if (silhouette) o->pose.enable_segmentation = 1;
    if ((st = kire_pose_create(&o->pose, pose, err))) return st;
    const char *note;
    s->backend = kire_pose_backend(*pose, &note);
    snprintf(s->backend_note, sizeof s->backend_note, "%s", note);
    return KIRE_OK;
}

/* One frame's pose (filter time tf) into r: BlazePose's, or the silhouette estimator's (its
 * features in *sf, NULL when nobody is found or for BlazePose), counted in s. */
static kire_status estimate_frame(kire_pose *pose, kire_sil_estimator *sil, const kire_track_opts *o, const kire_image *frame,
                                  double t, double tf, kire_pose_result *r, const kire_silhouette_frame **sf,
                                  kire_track_summary *s, kire_error *err)
{
    kire_status st;
    memset(r, 0, sizeof *r);
    *sf = NULL;
    if (pose) {
        if ((st = kire_pose_process(pose, frame, tf, r, err))) return st;
        double dms, lms;
        kire_pose_last_timing(pose, &dms, &lms);
        s->infer_ms += dms + lms;
    }
    if (!sil) return KIRE_OK;
    const float *mask = r->present ? r->mask : NULL;
    if ((st = kire_sil_estimator_frame(sil, frame, mask, r, sf, err))) return st;
    r->mask = mask;
    for (int k = 0; *sf && k < KIRE_SIL_POINTS; k++) s->points_found[k] += (*sf)->found[k];
    return o->silhouette_out ? kire_silhouette_track_add(o->silhouette_out, t, *sf, err) : KIRE_OK;
}

kire_status kire_track_video(const char *path, const kire_track_opts *opts, kire_landmarks *lm,
                             kire_track_summary *sum, kire_error *err)
{
    kire_track_opts o;
    if (opts) o = *opts;
    else kire_track_opts_default(&o);
    kire_track_summary s;
    memset(&s, 0, sizeof s);
    s.first_person = s.last_person = -1;
    if (o.end > 0 && o.end <= o.start)
        return kire_error_set(err, KIRE_ERR_ARG, "--end (%.3f s) must be after --start (%.3f s)", o.end, o.start);
    kire_video *v = NULL;
    kire_pose *pose = NULL;
    kire_sil_estimator *sil = NULL;
    kire_landmarks_writer json;
    int json_open = 0;
    kire_status st = kire_video_open(path, &v, err);
    if (st) return st;
    const kire_video_info *info = kire_video_get_info(v);
    if (info->is_image) o.pose.static_image_mode = 1;
    const int silhouette = o.estimator == KIRE_ESTIMATOR_SILHOUETTE;
    if ((st = open_estimators(path, &o, info, &pose, &sil, &s, err))) goto done;
    if (o.landmarks_out) {
        kire_landmarks_meta meta = {o.source_name ? o.source_name : path, info->width, info->height, info->fps,
                                    silhouette ? "silhouette" : kire_pose_model_name(o.pose.model)};
        if ((st = kire_landmarks_writer_open(&json, o.landmarks_out, &meta, o.overwrite, err))) goto done;
        json_open = 1;
    }
    s.width = info->width;
    s.height = info->height;
    s.fps = info->fps;
    if (lm) {
        lm->width = info->width;
        lm->height = info->height;
        lm->fps = info->fps > 0 ? info->fps : 30;
    }
    if (o.start > 0 && (st = kire_video_seek(v, o.start, err))) goto done;
    /* Expected frames, for progress: the container's count, else its duration times the rate. */
    int64_t total = info->frame_estimate;
    if ((total > 0 || info->duration > 0) && info->fps > 0) {
        double span = (o.end > 0 ? (o.end < info->duration || info->duration <= 0 ? o.end : info->duration)
                                 : info->duration) - o.start;
        if (span > 0) total = (int64_t)(span * info->fps + 0.5);
    }
    double t0 = kire_clock_seconds();
    for (int64_t i = 0;; i++) {
        const kire_image *frame;
        double t;
        int got;
        if ((st = kire_video_next(v, &frame, &t, &got, err))) goto done;
        if (!got) break;
        if (o.end > 0 && t >= o.end) break;
        double tf = o.fixed_timestep > 0 ? (double)(s.frames + 1) * o.fixed_timestep : t;
        kire_pose_result r;
        const kire_silhouette_frame *sf;
        if ((st = estimate_frame(pose, sil, &o, frame, t, tf, &r, &sf, &s, err))) goto done;
        if (r.present) {
            if (s.first_person < 0) s.first_person = s.frames;
            s.last_person = s.frames;
            s.frames_with_person++;
        }
        if (lm && (st = kire_landmarks_append(lm, t, &r, err))) goto done;
        if (json_open && (st = kire_landmarks_writer_frame(&json, t, &r, err))) goto done;
        if (o.on_frame) {
            kire_track_frame tf_ = {s.frames, t, frame, &r, info, sf};
            if ((st = o.on_frame(o.frame_user, &tf_, err))) goto done;
        }
        s.frames++;
        if (o.progress) {
            kire_progress p = {"tracking", s.frames, total > s.frames ? total : 0, kire_clock_seconds() - t0, t};
            if (o.progress(o.progress_user, &p)) {
                st = kire_error_set(err, KIRE_ERR_INTERRUPTED, "interrupted after %lld frames; nothing was written",
                                    (long long)s.frames);
                goto done;
            }
        }
    }
    s.seconds = kire_clock_seconds() - t0;
    if (s.frames == 0 && o.start > 0 && info->duration > 0 && o.start >= info->duration)
        st = kire_error_set(err, KIRE_ERR_ARG, "--start %g is past the end of %s (%.2f s long): give an earlier start", o.start,
                            path, info->duration);
    else if (s.frames == 0 && o.end > 0 && o.end <= o.start)
        st = kire_error_set(err, KIRE_ERR_ARG, "--end %g is not after --start %g: give an end later than the start", o.end, o.start);
    else if (s.frames == 0)
        st = kire_error_set(err, KIRE_ERR_FORMAT, "%s has no decodable frames%s (is it damaged?)", path,
                            o.start > 0 || o.end > 0 ? " in the chosen --start/--end range" : "");
    if (!st && json_open) {
        json_open = 0;
        st = kire_landmarks_writer_commit(&json, err);
    }
done:
    if (json_open) kire_landmarks_writer_abort(&json);
    kire_pose_free(pose);
    kire_sil_estimator_free(sil);
    kire_video_close(v);
    if (sum) *sum = s;
    return st;
}
