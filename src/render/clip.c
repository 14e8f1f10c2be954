/*
 * clip.c — the built-in demo clip: the demo motion rendered in the room by
 * a fixed camera, encoded to video, with its exact ground truth (camera,
 * true 3D joints, their projections) and the true motion as BVH.
 */
#include "kire/bvh.h"
#include "kire/fit.h"
#include "kire/io.h"
#include "kire/render.h"
#include "kire/video.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void kire_demo_clip_opts_default(kire_demo_clip_opts *o)
{
    memset(o, 0, sizeof *o);
    o->seconds = 4;
    o->fps = 30;
    o->width = 640;
    o->height = 480;
}

void kire_demo_camera(int width, int height, double angle_deg, kire_camera *cam)
{
    double a = angle_deg * M_PI / 180;
    const double pos[3] = {3.1 * sin(a), 1.05, 3.1 * cos(a)}, target[3] = {0, 0.92, 0};
    kire_camera_look_at(cam, width, height, 60.0, pos, target);
}

static kire_status write_truth(const char *path, int overwrite, const kire_camera *cam, const kire_motion *m,
                               const float *wp, const float *ep, kire_error *err)
{
    kire_atomic_file af;
    kire_status st = kire_atomic_open(&af, path, overwrite, err);
    if (st) return st;
    FILE *f = af.f;
    const int J = m->skel.n_joints;
    fprintf(f, "{\n\"format\": \"kire-truth\",\n\"units\": \"metres; world Y up, floor Y = 0; pixels from the top-left\",\n");
    fprintf(f, "\"camera\": {\"width\": %d, \"height\": %d, \"f\": %.6f, \"cx\": %.3f, \"cy\": %.3f, "
               "\"position\": [%.6f, %.6f, %.6f], \"world_to_camera\": [",
            cam->width, cam->height, cam->f, cam->cx, cam->cy, cam->pos[0], cam->pos[1], cam->pos[2]);
    for (int r = 0; r < 3; r++)
        fprintf(f, "%s[%.9f, %.9f, %.9f]", r ? ", " : "", cam->R[r][0], cam->R[r][1], cam->R[r][2]);
    fprintf(f, "], \"axes\": \"camera x right, y down, z forward\"},\n\"fps\": %.6f,\n\"joint_names\": [", 1.0 / m->frame_time);
    for (int j = 0; j < J; j++) fprintf(f, "%s\"%s\"", j ? ", " : "", m->skel.name[j]);
    fprintf(f, ", \"HeadTop\", \"LeftHandTip\", \"RightHandTip\", \"LeftToeTip\", \"RightToeTip\"],\n\"frames\": [\n");
    static const int ends[5] = {KIRE_J_HEAD, KIRE_J_LHAND, KIRE_J_RHAND, KIRE_J_LTOE, KIRE_J_RTOE};
    for (int k = 0; k < m->n_frames; k++) {
        fprintf(f, "%s{\"time\": %.6f, \"joints\": [", k ? ",\n" : "", k * m->frame_time);
        const float *pts[KIRE_J_COUNT + 5];
        int np = 0;
        for (int j = 0; j < J; j++) pts[np++] = &wp[((size_t)k * J + j) * 3];
        for (int e = 0; e < 5; e++) pts[np++] = &ep[((size_t)k * J + ends[e]) * 3];
        for (int i = 0; i < np; i++) fprintf(f, "%s[%.5f, %.5f, %.5f]", i ? ", " : "", pts[i][0], pts[i][1], pts[i][2]);
        fprintf(f, "], \"pixels\": [");
        for (int i = 0; i < np; i++) {
            float px[2] = {0, 0};
            kire_camera_project(cam, pts[i], px);
            fprintf(f, "%s[%.2f, %.2f]", i ? ", " : "", px[0], px[1]);
        }
        fprintf(f, "]}");
    }
    fprintf(f, "\n]\n}\n");
    return kire_atomic_commit(&af, err);
}

kire_status kire_render_demo_clip(const char *video_path, const kire_demo_clip_opts *opts, kire_error *err)
{
    kire_demo_clip_opts o;
    if (opts) o = *opts;
    else kire_demo_clip_opts_default(&o);
    kire_status st;
    if ((st = kire_output_check(video_path, o.overwrite, err))) return st;
    if (o.truth_json && (st = kire_output_check(o.truth_json, o.overwrite, err))) return st;
    if (o.truth_bvh && (st = kire_output_check(o.truth_bvh, o.overwrite, err))) return st;
    kire_motion m;
    if ((st = kire_demo_motion(o.seconds, o.fps, &m, err))) return st;
    const int J = m.skel.n_joints;
    size_t nfj = (size_t)m.n_frames * J;
    float *wp = malloc(nfj * 3 * sizeof(float)), *wr = malloc(nfj * 4 * sizeof(float)), *ep = malloc(nfj * 3 * sizeof(float));
    kire_raster r;
    memset(&r, 0, sizeof r);
    kire_video_writer *w = NULL;
    if (!wp || !wr || !ep) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto done;
    }
    kire_motion_fk(&m, wp, wr);
    kire_motion_fk_ends(&m, wp, wr, ep);
    kire_camera cam;
    kire_demo_camera(o.width, o.height, o.camera_angle_deg, &cam);
    if ((st = kire_raster_init(&r, &cam, err))) goto done;
    if ((st = kire_video_writer_open(video_path, o.width, o.height, o.fps, o.overwrite, &w, err))) goto done;
    for (int k = 0; k < m.n_frames; k++) {
        kire_render_room(&r);
        kire_render_figure(&r, &m, wp, wr, k);
        if ((st = kire_video_writer_frame(w, &r.img, err))) goto done;
    }
    if (o.truth_json && (st = write_truth(o.truth_json, o.overwrite, &cam, &m, wp, ep, err))) goto done;
    if (o.truth_bvh) {
        kire_bvh_write_opts bo = {0.01, o.overwrite};
        if ((st = kire_bvh_write(o.truth_bvh, &m, &bo, err))) goto done;
    }
    st = kire_video_writer_close(w, err);
    w = NULL;
done:
    kire_video_writer_abort(w);
    kire_raster_free(&r);
    free(wp);
    free(wr);
    free(ep);
    kire_motion_free(&m);
    return st;
}
