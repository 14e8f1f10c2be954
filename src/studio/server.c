/*
 * server.c — Kire Studio's HTTP side, the one module that uses
 * libmicrohttpd: the page and its scripts (a fixed list of files, never a
 * path from the request), uploads into the private folder (size-limited,
 * written under a name Kire makes), and the JSON/BVH/VMD the page asks
 * for, each computed by the library from the job's fitted motion.
 */
#define _GNU_SOURCE
#include "studio.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

typedef struct server {
    const studio_opts *o;
    studio_jobs jobs;
    char web[PATH_MAX];
    atomic_long views;            /* numbering of temporary outputs */
} server;

/* One request's state across libmicrohttpd's calls (uploads arrive in pieces). */
typedef struct request {
    studio_job *job;              /* upload: its job */
    int fd;                       /* upload: the file being written, -1 when none */
    size_t got;
    int too_big, failed;
} request;

/* ---- responses ---- */

static enum MHD_Result reply(struct MHD_Connection *c, unsigned code, const char *type, char *body, size_t len, int must_free)
{
    struct MHD_Response *r = MHD_create_response_from_buffer(len, body, must_free ? MHD_RESPMEM_MUST_FREE : MHD_RESPMEM_MUST_COPY);
    if (!r) return MHD_NO;
    MHD_add_response_header(r, "Content-Type", type);
    MHD_add_response_header(r, "Cache-Control", "no-store");
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    enum MHD_Result ret = MHD_queue_response(c, code, r);
    MHD_destroy_response(r);
    return ret;
}

/* {"error": msg} with the HTTP status for a Kire status. */
static enum MHD_Result reply_error(struct MHD_Connection *c, unsigned code, const char *msg)
{
    char q[2 * KIRE_ERROR_MSG_MAX], *body = malloc(sizeof q + 32);
    if (!body) return MHD_NO;
    kire_json_quote(msg, q, sizeof q);
    int n = snprintf(body, sizeof q + 32, "{\"error\":%s}", q);
    return reply(c, code, "application/json", body, (size_t)n, 1);
}

static unsigned http_code(kire_status st)
{
    return st == KIRE_ERR_ARG || st == KIRE_ERR_FORMAT || st == KIRE_ERR_UNSUPPORTED || st == KIRE_ERR_NO_PERSON ? 422 : 500;
}

/* A file (a fixed one of the page, or an upload), with byte ranges so the video can seek. */
static enum MHD_Result reply_file(struct MHD_Connection *c, const char *path, const char *type, const char *download_name)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) || !S_ISREG(sb.st_mode)) {
        if (fd >= 0) close(fd);
        return reply_error(c, MHD_HTTP_NOT_FOUND, "not found");
    }
    uint64_t size = (uint64_t)sb.st_size, from = 0, to = size ? size - 1 : 0;
    const char *range = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Range");
    int partial = 0;
    unsigned long long a, b;
    if (range && size && sscanf(range, "bytes=%llu-%llu", &a, &b) == 2 && a <= b && a < size) from = a, to = b < size ? b : size - 1, partial = 1;
    else if (range && size && sscanf(range, "bytes=%llu-", &a) == 1 && a < size) from = a, partial = 1;
    struct MHD_Response *r = MHD_create_response_from_fd_at_offset64(to - from + 1, fd, (int64_t)from);
    if (!r) {
        close(fd);
        return MHD_NO;
    }
    MHD_add_response_header(r, "Content-Type", type);
    MHD_add_response_header(r, "Accept-Ranges", "bytes");
    char h[160];
    if (partial) {
        snprintf(h, sizeof h, "bytes %llu-%llu/%llu", (unsigned long long)from, (unsigned long long)to, (unsigned long long)size);
        MHD_add_response_header(r, "Content-Range", h);
    }
    if (download_name) { /* an ASCII name for old clients, the UTF-8 one (RFC 6266) for the rest */
        char ascii[128], utf8[400];
        size_t na = 0, u = 0;
        for (const unsigned char *p = (const unsigned char *)download_name; *p && na + 1 < sizeof ascii && u + 4 < sizeof utf8; p++) {
            ascii[na++] = *p < 0x80 && *p != '"' ? (char)*p : '_';
            u += (size_t)snprintf(utf8 + u, sizeof utf8 - u, (*p < 0x80 && *p != '%' && *p != '"') ? "%c" : "%%%02X", *p);
        }
        ascii[na] = '\0';
        char disp[600];
        snprintf(disp, sizeof disp, "attachment; filename=\"%s\"; filename*=UTF-8''%s", ascii, utf8);
        MHD_add_response_header(r, "Content-Disposition", disp);
    }
    enum MHD_Result ret = MHD_queue_response(c, partial ? MHD_HTTP_PARTIAL_CONTENT : MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
}

/* ---- the page ---- */

static const struct {
    const char *url, *file, *type;
} page_files[] = {
    {"/", "index.html", "text/html; charset=utf-8"},
    {"/static/studio.js", "studio.js", "text/javascript; charset=utf-8"},
    {"/static/studio.css", "studio.css", "text/css; charset=utf-8"},
    {"/static/three.module.js", "node_modules/three/build/three.module.js", "text/javascript; charset=utf-8"},
    {"/static/three.core.js", "node_modules/three/build/three.core.js", "text/javascript; charset=utf-8"},
    {"/static/BVHLoader.js", "node_modules/three/examples/jsm/loaders/BVHLoader.js", "text/javascript; charset=utf-8"},
    {"/static/OrbitControls.js", "node_modules/three/examples/jsm/controls/OrbitControls.js", "text/javascript; charset=utf-8"},
    {"/static/GLTFLoader.js", "node_modules/three/examples/jsm/loaders/GLTFLoader.js", "text/javascript; charset=utf-8"},
    {"/static/character.js", "character.js", "text/javascript; charset=utf-8"},
    {"/utils/BufferGeometryUtils.js", "node_modules/three/examples/jsm/utils/BufferGeometryUtils.js", "text/javascript; charset=utf-8"},
    {"/utils/SkeletonUtils.js", "node_modules/three/examples/jsm/utils/SkeletonUtils.js", "text/javascript; charset=utf-8"},
};

static enum MHD_Result serve_page(server *s, struct MHD_Connection *c, const char *url)
{
    for (size_t i = 0; i < sizeof page_files / sizeof page_files[0]; i++)
        if (!strcmp(url, page_files[i].url)) {
            char p[PATH_MAX + 128];
            snprintf(p, sizeof p, "%s/%s", s->web, page_files[i].file);
            return reply_file(c, p, page_files[i].type, NULL);
        }
    return reply_error(c, MHD_HTTP_NOT_FOUND, "not found");
}

/* ---- settings from the query: the library's names (kire_convert_opts_set) ---- */

typedef struct query {
    kire_convert_opts opts;
    kire_error err;
    int bad;
    double opts_bvh_unit;         /* a VMD job's BVH download: the unit asked for (0: centimetres, as kire emphasize) */
    char json[4096];              /* the settings as a settings file */
    size_t json_n;
} query;

/* Settings the page may change after the fit: emphasis, and how the motion is written. */
static int allowed_after_fit(const kire_convert_option *s)
{
    return s->group == KIRE_OPTS_EMPHASIS || !strcmp(s->name, "in-place") || !strcmp(s->name, "units") || !strcmp(s->name, "keys") ||
           !strcmp(s->name, "mmd-scale") || !strcmp(s->name, "fk-legs");
}

static enum MHD_Result on_arg(void *cls, enum MHD_ValueKind kind, const char *key, const char *value)
{
    query *q = cls;
    const kire_convert_option *s = kire_convert_option_find(key);
    if (q->bad) return MHD_NO;
    if (!s || !allowed_after_fit(s) || (s->group == KIRE_OPTS_EMPHASIS && !strcmp(s->name, "limbs"))) {
        kire_error_set(&q->err, KIRE_ERR_ARG, "'%s' is not a setting the studio changes after tracking", key);
        q->bad = 1;
        return MHD_NO;
    }
    if (kire_convert_opts_set(&q->opts, s->name, s->value ? value : NULL, &q->err)) {
        q->bad = 1;
        return MHD_NO;
    }
    /* Echo it into the settings file: numbers as numbers, words as strings, switches as true. */
    char v[256];
    char *end;
    double d = value ? strtod(value, &end) : 0;
    if (!s->value) snprintf(v, sizeof v, "true");
    else if (value && end != value && !*end) /* the shortest form that reads back as the same number */
        for (int digits = 15; digits <= 17 && (snprintf(v, sizeof v, "%.*g", digits, d), strtod(v, NULL) != d); digits++) {}
    else kire_json_quote(value ? value : "", v, sizeof v);
    q->json_n += (size_t)snprintf(q->json + q->json_n, sizeof q->json - q->json_n, "%s\"%s\": %s", q->json_n > 1 ? ",\n  " : "\n  ",
                                  s->name, v);
    if (q->json_n >= sizeof q->json) q->json_n = sizeof q->json - 1;
    return MHD_YES;
}

static int read_query(struct MHD_Connection *c, query *q)
{
    memset(q, 0, sizeof *q);
    kire_convert_opts_default(&q->opts);
    q->json[0] = '{';
    q->json_n = 1;
    double dflt_unit = q->opts.bvh_unit;
    q->opts.bvh_unit = 0;
    MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND, on_arg, q);
    q->opts_bvh_unit = q->opts.bvh_unit; /* 0: none asked for (a VMD job's BVH: centimetres, as kire emphasize) */
    if (q->opts.bvh_unit == 0) q->opts.bvh_unit = dflt_unit; /* kire convert's default: centimetres */
    q->json_n += (size_t)snprintf(q->json + q->json_n, sizeof q->json - q->json_n, "\n}\n");
    return !q->bad;
}

/* ---- what the page asks of a job ---- */

static enum MHD_Result job_status(struct MHD_Connection *c, studio_job *j)
{
    static const char *const names[] = {"uploading", "queued", "tracking", "ready", "failed", "cancelled"};
    int state = atomic_load(&j->state);
    long frame = atomic_load(&j->frame), total = atomic_load(&j->total);
    char err[2 * KIRE_ERROR_MSG_MAX], name[300];
    kire_json_quote(state == JOB_FAILED || state == JOB_CANCELLED ? j->error : "", err, sizeof err);
    kire_json_quote(j->name, name, sizeof name);
    char *body = malloc(4096);
    if (!body) return MHD_NO;
    int n = snprintf(body, 4096,
                     "{\"id\":%d,\"name\":%s,\"state\":\"%s\",\"frame\":%ld,\"total\":%ld,\"seconds\":%.2f,\"error\":%s,"
                     "\"frames\":%d,\"fps\":%.6g,\"first\":%d,\"last\":%d,\"start_time\":%.6f,\"video\":%d}",
                     j->id, name, names[state], frame, total, j->elapsed, err, state == JOB_READY ? j->fitted.n_frames : 0,
                     state == JOB_READY && j->fitted.frame_time > 0 ? 1 / j->fitted.frame_time : 0, j->fit.first_frame,
                     j->fit.last_frame, j->fit.start_time, strcmp(j->ext, ".bvh") && strcmp(j->ext, ".vmd"));
    return reply(c, MHD_HTTP_OK, "application/json", body, (size_t)n, 1);
}

/* The image landmarks (x, y, visibility per point) of every frame, for the overlay. */
static enum MHD_Result job_landmarks(struct MHD_Connection *c, studio_job *j)
{
    const kire_landmarks *lm = &j->lm;
    size_t cap = 256 + (size_t)lm->n_frames * (KIRE_POSE_N * 3 * 12 + 40);
    char *b = malloc(cap);
    if (!b) return reply_error(c, 500, "out of memory");
    size_t n = (size_t)snprintf(b, cap, "{\"width\":%d,\"height\":%d,\"frames\":[", lm->width, lm->height);
    for (int f = 0; f < lm->n_frames; f++) {
        n += (size_t)snprintf(b + n, cap - n, "%s{\"t\":%.4f,\"p\":[", f ? "," : "", lm->time[f]);
        for (int k = 0; k < KIRE_POSE_N && lm->present[f]; k++) {
            const float *p = &lm->image[((size_t)f * KIRE_POSE_N + k) * 5];
            n += (size_t)snprintf(b + n, cap - n, "%s%.1f,%.1f,%.2f", k ? "," : "", p[0], p[1], p[3]);
        }
        n += (size_t)snprintf(b + n, cap - n, "]}");
    }
    n += (size_t)snprintf(b + n, cap - n, "]}");
    return reply(c, MHD_HTTP_OK, "application/json", b, n < cap ? n : cap - 1, 1);
}

/* The job's motion emphasised with the query's settings: through its MMD model for a VMD
 * (vout then holds the VMD), else on its fitted motion. Zeroed outputs on failure. */
static kire_status emphasise(const studio_job *j, const query *q, kire_vmd *vout, kire_emphasis_report *rep, kire_motion *out,
                             kire_error *err)
{
    memset(vout, 0, sizeof *vout);
    memset(out, 0, sizeof *out);
    return j->is_vmd ? kire_mmd_emphasize(&j->mmd, &j->vmd, &q->opts.emphasis, vout, rep, out, err)
                     : kire_emphasize(&j->fitted, &q->opts.emphasis, out, rep, err);
}

/* Each limb's control points before and after emphasis (the seed's Fig. 3 and 4). */
static enum MHD_Result job_blocks(struct MHD_Connection *c, studio_job *j, query *q)
{
    kire_motion out;
    kire_emphasis_report rep;
    kire_error err;
    kire_vmd vout;
    kire_status st = emphasise(j, q, &vout, &rep, &out, &err);
    kire_vmd_free(&vout);
    if (st) return reply_error(c, http_code(err.code), err.msg);
    size_t cap = 256, n = 0;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) cap += 128 + (size_t)rep.limb[l].blocks.n_cp * 40;
    char *b = malloc(cap);
    if (b) {
        n = (size_t)snprintf(b, cap, "{\"frames\":%d,\"fps\":%.6g,\"limbs\":[", out.n_frames, 1 / out.frame_time);
        for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
            const kire_limb_report *r = &rep.limb[l];
            n += (size_t)snprintf(b + n, cap - n, "%s{\"name\":\"%s\",\"found\":%d,\"cp\":[", l ? "," : "", kire_limb_names[l], r->found);
            for (int k = 0; r->found && k < r->blocks.n_cp; k++)
                n += (size_t)snprintf(b + n, cap - n, "%s[%d,%.2f,%d]", k ? "," : "", r->blocks.cp_frame[k],
                                      r->cp_new_frame ? r->cp_new_frame[k] : (float)r->blocks.cp_frame[k], r->blocks.cp_boundary[k]);
            n += (size_t)snprintf(b + n, cap - n, "]}");
        }
        n += (size_t)snprintf(b + n, cap - n, "]}");
    }
    kire_emphasis_report_free(&rep);
    kire_motion_free(&out);
    return b ? reply(c, MHD_HTTP_OK, "application/json", b, n < cap ? n : cap - 1, 1) : MHD_NO;
}

/* A new temporary output in the private folder, ending in ext. */
static void view_path(server *s, const char *ext, char path[400])
{
    snprintf(path, 400, "%s/view-%ld%s", s->jobs.dir, atomic_fetch_add(&s->views, 1), ext);
}

/* The download's name: the user's file name with its extension replaced by suffix. */
static void download_name(const studio_job *j, const char *suffix, char name[200])
{
    const char *dot = strrchr(j->name, '.');
    snprintf(name, 200, "%.*s%s", dot ? (int)(dot - j->name) : 100, j->name, suffix);
}

/* The blocks' numbers (kire_emphasis_write_stats, as --stats) or picture (kire_plot_blocks, as --plot). */
static enum MHD_Result job_stats_or_plot(server *s, struct MHD_Connection *c, studio_job *j, query *q, int plot)
{
    char path[400], name[200];
    view_path(s, plot ? ".png" : ".json", path);
    download_name(j, plot ? ".blocks.png" : ".stats.json", name);
    kire_motion out;
    kire_emphasis_report rep;
    kire_emphasis_metrics met;
    kire_error err;
    kire_vmd vout;
    memset(&met, 0, sizeof met);
    kire_status st = emphasise(j, q, &vout, &rep, &out, &err);
    kire_vmd_free(&vout);
    if (st) return reply_error(c, http_code(err.code), err.msg);
    if (out.n_frames == rep.base.n_frames) st = kire_emphasis_measure(&rep, &out, &met, &err);
    char title[300];
    snprintf(title, sizeof title, "Kire motion blocks: %.200s  (strength %.2g)", j->name, q->opts.emphasis.strength);
    if (!st) st = plot ? kire_plot_blocks(path, 0, title, &rep, &out, NULL, 0, &err)
                       : kire_emphasis_write_stats(path, 0, j->name, &q->opts.emphasis, &rep, &met, &err);
    kire_emphasis_metrics_free(&met);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&out);
    if (st) return reply_error(c, http_code(err.code), err.msg);
    enum MHD_Result r = reply_file(c, path, plot ? "image/png" : "application/json", name);
    unlink(path);
    return r;
}

/* A VMD job with the query's settings, as kire emphasize IN.vmd does it: the VMD, or the emphasised
 * motion as BVH, its IK solved (kire_mmd_bake), in centimetres unless the query names a unit. */
static enum MHD_Result vmd_motion(server *s, struct MHD_Connection *c, studio_job *j, query *q, const char *ext, int download,
                                  const char *path, const char *name)
{
    kire_vmd out;
    kire_motion em;
    kire_emphasis_report rep;
    kire_error err;
    kire_status st = emphasise(j, q, &out, &rep, &em, &err);
    int have_rep = !st, every;
    double moved;
    if (!st && !strcmp(ext, ".vmd") && q->opts.vmd_keys == KIRE_VMD_KEYS_BLOCKS)
        st = kire_mmd_keyframes(&j->mmd, &rep, 0.08, &out, &every, &moved, &err);
    if (!st && !strcmp(ext, ".vmd")) st = kire_vmd_write(path, &out, 0, &err);
    else if (!st) {
        kire_bvh_write_opts wo = {download && q->opts_bvh_unit > 0 ? q->opts_bvh_unit : 0.01, 0};
        if (!(st = kire_mmd_bake(&j->mmd, &j->vmd, &em, &err))) st = kire_bvh_write(path, &em, &wo, &err);
    }
    if (have_rep) kire_emphasis_report_free(&rep);
    kire_vmd_free(&out);
    kire_motion_free(&em);
    if (st) return reply_error(c, http_code(err.code), err.msg);
    enum MHD_Result r = reply_file(c, path, !strcmp(ext, ".vmd") ? "application/octet-stream" : "text/plain; charset=utf-8",
                                   download ? name : NULL);
    unlink(path);
    return r;
}

/* The motion with the query's settings, written by kire_convert_motion: the bytes kire convert writes. */
static enum MHD_Result job_motion(server *s, struct MHD_Connection *c, studio_job *j, query *q, const char *ext, int download)
{
    char path[400], name[200];
    view_path(s, ext, path);
    download_name(j, ext, name);
    kire_convert_summary sum;
    kire_error err;
    if (j->is_vmd) return vmd_motion(s, c, j, q, ext, download, path, name);
    if (kire_convert_motion(&j->fitted, path, &q->opts, &sum, &err)) return reply_error(c, http_code(err.code), err.msg);
    enum MHD_Result r = reply_file(c, path, !strcmp(ext, ".vmd") ? "application/octet-stream" : "text/plain; charset=utf-8",
                                   download ? name : NULL);
    unlink(path); /* the response holds the open file */
    return r;
}

static enum MHD_Result job_request(server *s, struct MHD_Connection *c, const char *method, int id, const char *what)
{
    studio_job *j = studio_job_get(&s->jobs, id);
    if (!j) return reply_error(c, MHD_HTTP_NOT_FOUND, "no such job");
    int post = !strcmp(method, "POST");
    if (!*what && !post) return job_status(c, j);
    if (!strcmp(what, "/cancel") && post) {
        atomic_store(&j->cancel, 1);
        return job_status(c, j);
    }
    if (post) return reply_error(c, MHD_HTTP_METHOD_NOT_ALLOWED, "not allowed");
    if (!strcmp(what, "/video")) {
        static const char *const types[][2] = {{".mp4", "video/mp4"}, {".m4v", "video/mp4"}, {".mov", "video/quicktime"},
                                               {".webm", "video/webm"}, {".mkv", "video/x-matroska"}, {".avi", "video/x-msvideo"},
                                               {".jpg", "image/jpeg"}, {".jpeg", "image/jpeg"}, {".png", "image/png"}, {".bvh", "text/plain; charset=utf-8"}};
        const char *type = "application/octet-stream";
        for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
            if (!strcmp(j->ext, types[i][0])) type = types[i][1];
        return atomic_load(&j->state) == JOB_UPLOADING ? reply_error(c, 409, "still uploading") : reply_file(c, j->path, type, NULL);
    }
    if (atomic_load(&j->state) != JOB_READY) return reply_error(c, 409, "the clip is not converted yet");
    if (!strcmp(what, "/landmarks.json")) return job_landmarks(c, j);
    if (!strcmp(what, "/download.landmarks.json")) { /* Kire's landmark file, as kire landmarks writes it */
        char p[4400], name[200];
        download_name(j, ".landmarks.json", name);
        snprintf(p, sizeof p, "%s.landmarks.json", j->path);
        return reply_file(c, p, "application/json", name);
    }
    query q;
    if (!read_query(c, &q)) return reply_error(c, MHD_HTTP_BAD_REQUEST, q.err.msg);
    if (!strcmp(what, "/blocks.json")) return job_blocks(c, j, &q);
    if (!strcmp(what, "/motion.bvh")) return job_motion(s, c, j, &q, ".bvh", 0);
    if (!strcmp(what, "/download.bvh")) return job_motion(s, c, j, &q, ".bvh", 1);
    if (!strcmp(what, "/download.vmd")) return job_motion(s, c, j, &q, ".vmd", 1);
    if (!strcmp(what, "/download.stats.json")) return job_stats_or_plot(s, c, j, &q, 0);
    if (!strcmp(what, "/download.blocks.png")) return job_stats_or_plot(s, c, j, &q, 1);
    if (!strcmp(what, "/settings.json")) {
        struct MHD_Response *r = MHD_create_response_from_buffer(q.json_n, q.json, MHD_RESPMEM_MUST_COPY);
        if (!r) return MHD_NO;
        MHD_add_response_header(r, "Content-Type", "application/json");
        MHD_add_response_header(r, "Content-Disposition", "attachment; filename=\"kire-settings.json\"");
        enum MHD_Result ret = MHD_queue_response(c, MHD_HTTP_OK, r);
        MHD_destroy_response(r);
        return ret;
    }
    return reply_error(c, MHD_HTTP_NOT_FOUND, "not found");
}

/* ---- uploads: POST /api/jobs?model=M, the file as the body, its name in X-Kire-Name ---- */

static enum MHD_Result upload(server *s, struct MHD_Connection *c, request *rq, const char *data, size_t *size)
{
    if (rq->failed && !rq->job) { /* answered already: drop the rest of the body */
        *size = 0;
        return MHD_YES;
    }
    if (!rq->job) { /* the first call: headers only */
        const char *len = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
        if (len && strtoull(len, NULL, 10) > s->o->max_upload) rq->too_big = 1;
        const char *name = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "X-Kire-Name");
        const char *model = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "model");
        char msg[200];
        if (rq->too_big) { /* refused before a byte of the body is read */
            rq->failed = 1;
            snprintf(msg, sizeof msg, "the file is larger than the studio takes (%zu MB): trim it, or start kire studio with a "
                                      "larger --max-upload", s->o->max_upload >> 20);
            return reply_error(c, 413, msg);
        }
        if (!(rq->job = studio_job_new(&s->jobs, name, model))) {
            rq->failed = 1;
            return reply_error(c, MHD_HTTP_SERVICE_UNAVAILABLE, "the studio holds as many clips as it keeps: restart it to start over");
        }
        if ((rq->fd = open(rq->job->path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600)) < 0) rq->failed = 1;
        return MHD_YES;
    }
    if (*size) { /* a piece of the body */
        if (rq->got + *size > s->o->max_upload) rq->too_big = 1;
        if (rq->fd >= 0 && !rq->too_big && write(rq->fd, data, *size) != (ssize_t)*size) rq->failed = 1;
        rq->got += *size;
        *size = 0;
        return MHD_YES;
    }
    if (rq->fd >= 0) close(rq->fd);
    rq->fd = -1;
    char msg[200];
    if (rq->too_big || rq->failed || !rq->got) {
        snprintf(msg, sizeof msg, rq->too_big ? "the file is larger than the studio takes (%zu MB): trim it, or start kire studio "
                                                "with a larger --max-upload"
                                  : rq->got ? "the upload could not be stored (disk full?)" : "the upload was empty",
                 s->o->max_upload >> 20);
        if (rq->job) studio_job_drop(&s->jobs, rq->job, msg);
        rq->job = NULL;
        return reply_error(c, rq->too_big ? 413 : rq->got ? 500 : MHD_HTTP_BAD_REQUEST, msg);
    }
    studio_job_queue(&s->jobs, rq->job);
    char *body = malloc(64);
    if (!body) return MHD_NO;
    int n = snprintf(body, 64, "{\"id\":%d}", rq->job->id);
    rq->job = NULL; /* queued: the request no longer owns it */
    return reply(c, MHD_HTTP_CREATED, "application/json", body, (size_t)n, 1);
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url, const char *method, const char *version,
                                  const char *data, size_t *size, void **con_cls)
{
    server *s = cls;
    int is_upload = !strcmp(method, "POST") && !strcmp(url, "/api/jobs");
    if (!*con_cls) {
        request *rq = calloc(1, sizeof *rq);
        if (!rq) return MHD_NO;
        rq->fd = -1;
        *con_cls = rq;
        if (!is_upload) return MHD_YES; /* answered on the next call, once the (empty) body is in */
    }
    request *rq = *con_cls;
    if (is_upload) return upload(s, c, rq, data, size);
    if (*size) { /* a body nobody asked for */
        *size = 0;
        return MHD_YES;
    }
    if (strcmp(method, "GET") && strcmp(method, "HEAD") && strcmp(method, "POST"))
        return reply_error(c, MHD_HTTP_METHOD_NOT_ALLOWED, "not allowed");
    int id, at = 0;
    if (sscanf(url, "/api/jobs/%d%n", &id, &at) == 1 && at > 0) return job_request(s, c, method, id, url + at);
    if (!strcmp(url, "/api/info")) {
        char *b = malloc(256);
        if (!b) return MHD_NO;
        int n = snprintf(b, 256, "{\"version\":\"%s\",\"max_upload\":%zu}", kire_version(), s->o->max_upload);
        return reply(c, MHD_HTTP_OK, "application/json", b, (size_t)n, 1);
    }
    return serve_page(s, c, url);
}

/* A request ended (answered, or the client went away mid-upload): its state freed, a partial upload removed. */
static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls, enum MHD_RequestTerminationCode toe)
{
    server *s = cls;
    request *rq = *con_cls;
    if (!rq) return;
    if (rq->fd >= 0) close(rq->fd);
    if (rq->job) studio_job_drop(&s->jobs, rq->job, "the upload was interrupted");
    free(rq);
    *con_cls = NULL;
}

/* ---- the server ---- */

/* The page's folder: given, $KIRE_STUDIO_DIR, ../share/kire/studio beside the program, the source tree. */
static int find_web(const studio_opts *o, char *out, size_t cap)
{
    char self[PATH_MAX], c2[PATH_MAX + 64];
    const char *env = getenv("KIRE_STUDIO_DIR");
    const char *cand[4] = {o->web_dir, env && *env ? env : NULL, NULL, KIRE_STUDIO_DIR_DEFAULT};
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n > 0) {
        self[n] = '\0';
        char *slash = strrchr(self, '/');
        if (slash) *slash = '\0';
        snprintf(c2, sizeof c2, "%s/../share/kire/studio", self);
        cand[2] = c2;
    }
    for (int i = 0; i < 4; i++) {
        char p[PATH_MAX + 128];
        if (!cand[i]) continue;
        snprintf(p, sizeof p, "%s/node_modules/three/build/three.module.js", cand[i]);
        if (access(p, R_OK) == 0) return snprintf(out, cap, "%s", cand[i]) < (int)cap;
    }
    return 0;
}

/* Listens on o->host:o->port (the default port taken: any free one). NULL when it cannot. */
static struct MHD_Daemon *listen_on(server *s, const studio_opts *o, struct sockaddr_in *addr)
{
    struct MHD_Daemon *d = NULL;
    for (int attempt = 0; attempt < 2 && !d; attempt++) {
        if (attempt == 1 && o->port) break; /* a port the user gave: that one or none */
        addr->sin_port = htons((uint16_t)(attempt == 0 ? (o->port ? o->port : 8421) : 0));
        d = MHD_start_daemon(MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL, 0, NULL, NULL, on_request, s,
                             MHD_OPTION_SOCK_ADDR, (struct sockaddr *)addr, MHD_OPTION_THREAD_POOL_SIZE, 4,
                             MHD_OPTION_CONNECTION_LIMIT, 512, MHD_OPTION_CONNECTION_TIMEOUT, 60, MHD_OPTION_NOTIFY_COMPLETED,
                             on_completed, s, MHD_OPTION_END);
    }
    return d;
}

/* The page in the user's browser (xdg-open), quietly; a missing browser is no error. Two forks,
 * so the opener is nobody's child to wait for. */
static void open_browser(const char *url)
{
    pid_t pid = fork();
    if (pid > 0) {
        waitpid(pid, NULL, 0);
        return;
    }
    if (pid < 0) return;
    if (fork() != 0) _exit(0);
    int devnull = open("/dev/null", O_WRONLY);
    if (devnull >= 0) dup2(devnull, 1), dup2(devnull, 2);
    execlp("xdg-open", "xdg-open", url, (char *)NULL);
    _exit(127);
}

kire_status studio_serve(const studio_opts *o, volatile int *stop, kire_error *err)
{
    server *s = calloc(1, sizeof *s);
    if (!s) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    s->o = o;
    if (!find_web(o, s->web, sizeof s->web)) {
        free(s);
        return kire_error_set(err, KIRE_ERR_IO, "Kire Studio's page and three.js are not installed: run 'make setup' "
                                                "(it fetches three from npm into studio/node_modules), or set KIRE_STUDIO_DIR");
    }
    struct sockaddr_in addr;
    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    if (inet_pton(AF_INET, o->host, &addr.sin_addr) != 1) {
        free(s);
        return kire_error_set(err, KIRE_ERR_ARG, "--host %s is not an IPv4 address (e.g. 127.0.0.1)", o->host);
    }
    kire_status st = studio_jobs_start(&s->jobs, o->max_jobs, err);
    if (st) {
        free(s);
        return st;
    }
    struct MHD_Daemon *d = listen_on(s, o, &addr);
    if (!d) {
        studio_jobs_stop(&s->jobs);
        free(s);
        return kire_error_set(err, KIRE_ERR_IO, "cannot listen on %s:%d (in use? give another --port)", o->host, o->port);
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(d, MHD_DAEMON_INFO_BIND_PORT);
    int port = info ? info->port : o->port;
    char url[80];
    snprintf(url, sizeof url, "http://%s:%d/", o->host, port);
    if (!o->quiet) fprintf(stderr, "kire studio: %s (Ctrl-C stops it; uploads are kept in %s until then)\n", url, s->jobs.dir);
    fflush(stderr);
    if (o->open_browser) open_browser(url);
    while (!*stop) usleep(100 * 1000);
    MHD_stop_daemon(d);
    studio_jobs_stop(&s->jobs);
    free(s);
    return KIRE_OK;
}
