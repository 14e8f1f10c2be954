/*
 * clip.c — the built-in demo clip: the demo motion rendered in the room by
 * a fixed camera, encoded to video, with its exact ground truth (camera,
 * true 3D joints, their projections) and the true motion as BVH.
 */
#include "kire/bvh.h"
#include "kire/landmarks.h"
#include "kire/motion.h"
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

/* The nearest demo camera (same height, angle and aim) that keeps every
 * frame's hips, 0.45 m either side, inside the picture and no nearer than
 * the whole figure needs. */
static void camera_for_path(int width, int height, double angle_deg, const float *wp, int J, int F, kire_camera *cam)
{
    double tan_v = tan(30 * M_PI / 180) * height / width, d_min = fmax(3.1, 1.15 / tan_v);
    for (double d = d_min; d < 40; d += 0.1) {
        double a = angle_deg * M_PI / 180;
        const double pos[3] = {d * sin(a), 1.05, d * cos(a)}, target[3] = {0, 0.92, 0};
        kire_camera_look_at(cam, width, height, 60.0, pos, target);
        int ok = 1;
        for (int k = 0; k < F && ok; k++) {
            const float *h = &wp[(size_t)k * J * 3];
            for (int e = -1; e <= 1 && ok; e += 2) {
                double p[3] = {h[0] - pos[0] + e * 0.45 * cam->R[0][0], h[1] - pos[1], h[2] - pos[2] + e * 0.45 * cam->R[0][2]};
                double x = cam->R[0][0] * p[0] + cam->R[0][1] * p[1] + cam->R[0][2] * p[2];
                double z = cam->R[2][0] * p[0] + cam->R[2][1] * p[1] + cam->R[2][2] * p[2];
                ok = z >= d_min - 0.3 && fabs(x) / z < 0.92 * tan(30 * M_PI / 180);
            }
        }
        if (ok) return;
    }
}

void kire_demo_camera(int width, int height, double angle_deg, kire_camera *cam)
{
    /* Far enough for the whole figure in the frame's height. */
    double tan_v = tan(30 * M_PI / 180) * height / width;
    double a = angle_deg * M_PI / 180, d = fmax(3.1, 1.15 / tan_v);
    const double pos[3] = {d * sin(a), 1.05, d * cos(a)}, target[3] = {0, 0.92, 0};
    kire_camera_look_at(cam, width, height, 60.0, pos, target);
}

/* Frames [start, start + seconds) of a BVH at about fps (every step-th frame), on Kire's skeleton. */
static kire_status bvh_motion(const kire_demo_clip_opts *o, kire_motion *out, kire_error *err)
{
    kire_motion src, cut;
    kire_status st = kire_bvh_read(o->motion_bvh, NULL, &src, err);
    if (st) return st;
    int step = (int)lround(1.0 / (src.frame_time * o->fps));
    if (step < 1) step = 1;
    int f0 = (int)lround(o->motion_start / src.frame_time), avail = (src.n_frames - f0 + step - 1) / step;
    int n = o->seconds > 0 ? (int)lround(o->seconds / (src.frame_time * step)) : avail;
    if (n > avail) n = avail;
    if (f0 < 0 || n < 1) {
        kire_motion_free(&src);
        return kire_error_set(err, KIRE_ERR_ARG, "%s has %d frames: --motion-start %g s is past its end", o->motion_bvh,
                              src.n_frames, o->motion_start);
    }
    if ((st = kire_motion_alloc(&cut, &src.skel, n, src.frame_time * step, err))) {
        kire_motion_free(&src);
        return st;
    }
    const size_t J = (size_t)src.skel.n_joints;
    for (int k = 0; k < n; k++) {
        size_t f = (size_t)f0 + (size_t)k * step;
        memcpy(&cut.local_pos[k * J * 3], &src.local_pos[f * J * 3], J * 3 * sizeof(float));
        memcpy(&cut.local_rot[k * J * 4], &src.local_rot[f * J * 4], J * 4 * sizeof(float));
    }
    kire_motion_free(&src);
    st = kire_fit_retarget(&cut, out, err);
    kire_motion_free(&cut);
    return st;
}

static int cmpf(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* Centres the hips' path over the origin and stands the shoes on the floor;
 * returns how far the hips stray from the origin (m). */
static double place_on_floor(kire_motion *m, float *wp, float *wr, float *ep)
{
    const int J = m->skel.n_joints, F = m->n_frames;
    kire_motion_fk(m, wp, wr);
    kire_motion_fk_ends(m, wp, wr, ep);
    float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
    float *low = malloc((size_t)F * sizeof *low);
    for (int k = 0; k < F; k++) {
        const float *h = &wp[(size_t)k * J * 3];
        for (int c = 0; c < 2; c++) lo[c] = fminf(lo[c], h[2 * c]), hi[c] = fmaxf(hi[c], h[2 * c]);
        float l = 1e30f;
        static const int feet[4] = {KIRE_J_LFOOT, KIRE_J_RFOOT, KIRE_J_LTOE, KIRE_J_RTOE};
        for (int e = 0; e < 4; e++)
            l = fminf(l, e < 2 ? wp[((size_t)k * J + feet[e]) * 3 + 1] - 0.07f : ep[((size_t)k * J + feet[e]) * 3 + 1] - 0.01f);
        if (low) low[k] = l;
    }
    float floor_off = 0;
    if (low) { /* a planted heel puts the ankle 7 cm up, a planted toe tip 1 cm */
        qsort(low, (size_t)F, sizeof *low, cmpf);
        floor_off = low[F / 20];
    }
    free(low);
    float cx = 0.5f * (lo[0] + hi[0]), cz = 0.5f * (lo[1] + hi[1]);
    double reach = 0;
    for (int k = 0; k < F; k++) {
        float *r = &m->local_pos[(size_t)k * J * 3];
        r[0] -= cx, r[1] -= floor_off, r[2] -= cz;
        reach = fmax(reach, hypot(r[0], r[2]));
    }
    kire_motion_fk(m, wp, wr);
    kire_motion_fk_ends(m, wp, wr, ep);
    return reach;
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
    if ((st = kire_output_check(video_path, o.overwrite, err)) || (st = kire_video_writer_check(video_path, err))) return st;
    if (o.truth_json && (st = kire_output_check(o.truth_json, o.overwrite, err))) return st;
    if (o.truth_bvh && (st = kire_output_check(o.truth_bvh, o.overwrite, err))) return st;
    kire_motion m;
    if (o.motion_bvh) st = bvh_motion(&o, &m, err);
    else st = kire_demo_motion(o.seconds, o.fps, &m, err);
    if (st) return st;
    o.fps = 1.0 / m.frame_time;
    const int J = m.skel.n_joints;
    size_t nfj = (size_t)m.n_frames * J;
    float *wp = malloc(nfj * 3 * sizeof(float)), *wr = malloc(nfj * 4 * sizeof(float)), *ep = malloc(nfj * 3 * sizeof(float));
    kire_raster r;
    memset(&r, 0, sizeof r);
    kire_video_writer *w = NULL;
    int batch = 0;
    if (!wp || !wr || !ep) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto done;
    }
    double reach = 0;
    if (o.motion_bvh) reach = place_on_floor(&m, wp, wr, ep);
    else {
        kire_motion_fk(&m, wp, wr);
        kire_motion_fk_ends(&m, wp, wr, ep);
    }
    kire_camera cam;
    if (o.motion_bvh) camera_for_path(o.width, o.height, o.camera_angle_deg, wp, J, m.n_frames, &cam);
    else kire_demo_camera(o.width, o.height, o.camera_angle_deg, &cam);
    if ((st = kire_raster_init(&r, &cam, err))) goto done;
    kire_output_batch_begin(); /* the video and its truth files together or not at all */
    batch = 1;
    if ((st = kire_video_writer_open(video_path, o.width, o.height, o.fps, o.overwrite, &w, err))) goto done;
    for (int k = 0; k < m.n_frames; k++) {
        if (o.motion_bvh) kire_render_room_sized(&r, fmin(-1.6, -(reach + 0.8)), 2.2 * reach + 4);
        else kire_render_room(&r);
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
    if (!st) {
        batch = 0;
        st = kire_output_batch_commit(err);
    }
done:
    kire_video_writer_abort(w);
    if (batch) kire_output_batch_abort();
    kire_raster_free(&r);
    free(wp);
    free(wr);
    free(ep);
    kire_motion_free(&m);
    return st;
}
