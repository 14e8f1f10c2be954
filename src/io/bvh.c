/*
 * bvh.c — BVH reader and writer. Parse into file-shaped data first (with
 * line numbers for every token), then convert to kire_motion (metres,
 * quaternions). Writing goes through an atomic temporary file.
 */
#include "kire/bvh.h"
#include "kire/io.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BVH_MAX_JOINTS 4096
#define BVH_MAX_DEPTH 256

typedef struct lexer {
    const char *s, *end, *p;
    int line;
    const char *name;
    kire_error *err;
    /* current token */
    const char *tok;
    size_t tlen;
    int tline;
    int out_of_range; /* the last number read was finite but beyond BVH_MAX_VALUE */
} lexer;

/* Larger numbers are no motion (100 km in centimetres): refused, so no inf reaches the motion. */
#define BVH_MAX_VALUE 1e7

static int next(lexer *lx)
{
    while (lx->p < lx->end && isspace((unsigned char)*lx->p)) {
        if (*lx->p == '\n') lx->line++;
        lx->p++;
    }
    lx->tline = lx->line;
    if (lx->p >= lx->end) {
        lx->tok = NULL;
        lx->tlen = 0;
        return 0;
    }
    lx->tok = lx->p;
    if (*lx->p == '{' || *lx->p == '}') {
        lx->p++;
    } else {
        while (lx->p < lx->end && !isspace((unsigned char)*lx->p) && *lx->p != '{' && *lx->p != '}') lx->p++;
    }
    lx->tlen = (size_t)(lx->p - lx->tok);
    return 1;
}

static kire_status lerr(lexer *lx, const char *what)
{
    char found[40] = "end of file";
    if (lx->tok) {
        size_t n = lx->tlen < 30 ? lx->tlen : 30;
        snprintf(found, sizeof found, "'%.*s'", (int)n, lx->tok);
    }
    if (lx->out_of_range)
        return kire_error_set(lx->err, KIRE_ERR_FORMAT, "%s:%d: %s, found %s: a number beyond ±1e7 is no motion (damaged file?)",
                              lx->name, lx->tline, what, found);
    return kire_error_set(lx->err, KIRE_ERR_FORMAT, "%s:%d: %s, found %s (is this a BVH file?)", lx->name,
                          lx->tline, what, found);
}

static int tok_is(const lexer *lx, const char *w)
{
    size_t n = strlen(w);
    return lx->tok && lx->tlen == n && strncasecmp(lx->tok, w, n) == 0;
}

static int tok_num(lexer *lx, double *v)
{
    if (!lx->tok || lx->tlen >= 64) return 0;
    char buf[64];
    memcpy(buf, lx->tok, lx->tlen);
    buf[lx->tlen] = '\0';
    char *e;
    errno = 0;
    *v = strtod(buf, &e);
    if (*e != '\0' || e == buf) return 0;
    lx->out_of_range = !(fabs(*v) <= BVH_MAX_VALUE); /* inf and nan too */
    return !lx->out_of_range;
}

typedef struct bvh_file {
    kire_skeleton skel;
    int n;
    int n_frames;
    double frame_time;
    int total_channels;
} bvh_file;

static kire_status expect_num(lexer *lx, double *v, const char *what)
{
    if (!next(lx) || !tok_num(lx, v)) return lerr(lx, what);
    return KIRE_OK;
}

static kire_status parse_joint(lexer *lx, bvh_file *b, int parent, int depth)
{
    if (depth > BVH_MAX_DEPTH) return lerr(lx, "hierarchy nested too deeply");
    if (b->n >= BVH_MAX_JOINTS) return lerr(lx, "too many joints");
    int j = b->n++;
    kire_skeleton *s = &b->skel;
    s->parent[j] = parent;
    /* The name is the rest of the line. */
    const char *q = lx->p;
    while (q < lx->end && (*q == ' ' || *q == '\t')) q++;
    const char *e = q;
    while (e < lx->end && *e != '\n' && *e != '\r' && *e != '{') e++;
    while (e > q && (e[-1] == ' ' || e[-1] == '\t')) e--;
    if (e == q) {
        next(lx);
        return lerr(lx, "expected a joint name");
    }
    size_t n = (size_t)(e - q) < KIRE_NAME_MAX - 1 ? (size_t)(e - q) : KIRE_NAME_MAX - 1;
    /* A long name is cut before a whole UTF-8 character, never inside one. */
    if (n < (size_t)(e - q))
        while (n > 0 && ((unsigned char)q[n] & 0xC0) == 0x80) n--;
    memcpy(s->name[j], q, n);
    s->name[j][n] = '\0';
    lx->p = e;
    if (!next(lx) || !tok_is(lx, "{")) return lerr(lx, "expected '{' after the joint name");
    if (!next(lx) || !tok_is(lx, "OFFSET")) return lerr(lx, "expected OFFSET");
    kire_status st;
    for (int c = 0; c < 3; c++) {
        double v;
        if ((st = expect_num(lx, &v, "expected three OFFSET numbers"))) return st;
        s->offset[j][c] = (float)v;
    }
    if (!next(lx)) return lerr(lx, "expected CHANNELS");
    if (tok_is(lx, "CHANNELS")) {
        double nc;
        if ((st = expect_num(lx, &nc, "expected the number of channels"))) return st;
        if (nc < 0 || nc > 6 || nc != floor(nc)) return lerr(lx, "channel count must be 0 to 6");
        s->n_channels[j] = (uint8_t)nc;
        for (int c = 0; c < (int)nc; c++) {
            static const char *names[6] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
            if (!next(lx)) return lerr(lx, "expected a channel name");
            int code = -1;
            for (int k = 0; k < 6; k++)
                if (tok_is(lx, names[k])) code = k;
            if (code < 0) return lerr(lx, "expected a channel name (Xposition ... Zrotation)");
            for (int k = 0; k < c; k++)
                if (s->channel[j][k] == code) return lerr(lx, "channel listed twice");
            s->channel[j][c] = (uint8_t)code;
        }
        b->total_channels += (int)nc;
        next(lx);
    }
    for (;;) {
        if (tok_is(lx, "}")) return KIRE_OK;
        if (tok_is(lx, "JOINT")) {
            if ((st = parse_joint(lx, b, j, depth + 1))) return st;
            next(lx);
        } else if (tok_is(lx, "End")) {
            if (!next(lx) || !tok_is(lx, "Site")) return lerr(lx, "expected 'End Site'");
            if (s->has_end[j]) return lerr(lx, "a joint has two End Sites");
            if (!next(lx) || !tok_is(lx, "{")) return lerr(lx, "expected '{' after End Site");
            if (!next(lx) || !tok_is(lx, "OFFSET")) return lerr(lx, "expected OFFSET in End Site");
            for (int c = 0; c < 3; c++) {
                double v;
                if ((st = expect_num(lx, &v, "expected three OFFSET numbers"))) return st;
                s->end_offset[j][c] = (float)v;
            }
            if (!next(lx) || !tok_is(lx, "}")) return lerr(lx, "expected '}' closing End Site");
            s->has_end[j] = 1;
            next(lx);
        } else {
            return lerr(lx, "expected JOINT, End Site or '}'");
        }
    }
}

double kire_bvh_guess_unit(const kire_skeleton *s)
{
    /* Extent of the rest pose (offsets summed, no rotation). */
    float (*pos)[3] = malloc((size_t)s->n_joints * sizeof *pos);
    if (!pos) return 1.0;
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (int j = 0; j < s->n_joints; j++) {
        for (int c = 0; c < 3; c++) {
            pos[j][c] = s->offset[j][c] + (s->parent[j] >= 0 && j > 0 ? pos[s->parent[j]][c] : 0);
            if (s->parent[j] < 0) pos[j][c] = 0;
            lo[c] = fminf(lo[c], pos[j][c]);
            hi[c] = fmaxf(hi[c], pos[j][c]);
            if (s->has_end[j]) {
                float e = pos[j][c] + s->end_offset[j][c];
                lo[c] = fminf(lo[c], e);
                hi[c] = fmaxf(hi[c], e);
            }
        }
    }
    free(pos);
    double ext = 0;
    for (int c = 0; c < 3; c++) ext = fmax(ext, hi[c] - lo[c]);
    if (ext <= 0) return 1.0;
    if (ext >= 0.4 && ext <= 4) return 1.0;          /* metres */
    if (ext >= 40 && ext <= 400) return 0.01;        /* centimetres */
    if (ext >= 400 && ext <= 4000) return 0.001;     /* millimetres */
    if (ext >= 12 && ext < 40) return 0.056444;      /* CMU's units (inches x 1/0.45) */
    return 1.7 / ext;                                 /* scale to a 1.7 m person */
}

static void axes_of(const kire_skeleton *s, int j, int *rot_axes, int *n_rot)
{
    *n_rot = 0;
    for (int c = 0; c < s->n_channels[j]; c++)
        if (s->channel[j][c] >= KIRE_CH_XROT) rot_axes[(*n_rot)++] = s->channel[j][c] - KIRE_CH_XROT;
}

kire_status kire_bvh_parse(const char *text, size_t len, const char *name, const kire_bvh_read_opts *opts,
                           kire_motion *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    if (len >= 3 && !memcmp(text, "\xEF\xBB\xBF", 3)) { /* a UTF-8 byte-order mark, as some editors write */
        text += 3;
        len -= 3;
    }
    lexer lx = {text, text + len, text, 1, name, err, NULL, 0, 1, 0};
    bvh_file b;
    memset(&b, 0, sizeof b);
    kire_status st = kire_skeleton_alloc(&b.skel, BVH_MAX_JOINTS, err);
    if (st) return st;
    float *values = NULL;
    if (!next(&lx) || !tok_is(&lx, "HIERARCHY")) {
        st = lerr(&lx, "expected HIERARCHY at the start");
        goto done;
    }
    if (!next(&lx) || !tok_is(&lx, "ROOT")) {
        st = lerr(&lx, "expected ROOT");
        goto done;
    }
    if ((st = parse_joint(&lx, &b, -1, 0))) goto done;
    if (!next(&lx) || !tok_is(&lx, "MOTION")) {
        st = lerr(&lx, tok_is(&lx, "ROOT") ? "only one ROOT is supported" : "expected MOTION after the hierarchy");
        goto done;
    }
    double nf, ft;
    if (!next(&lx) || !tok_is(&lx, "Frames:")) {
        st = lerr(&lx, "expected 'Frames:'");
        goto done;
    }
    if ((st = expect_num(&lx, &nf, "expected the number of frames"))) goto done;
    if (nf < 0 || nf != floor(nf) || nf > 10000000) {
        st = lerr(&lx, "bad number of frames");
        goto done;
    }
    if (!next(&lx) || !tok_is(&lx, "Frame") || !next(&lx) || !tok_is(&lx, "Time:")) {
        st = lerr(&lx, "expected 'Frame Time:'");
        goto done;
    }
    if ((st = expect_num(&lx, &ft, "expected the frame time in seconds"))) goto done;
    if (!(ft >= 1e-4 && ft <= 10)) {
        st = lerr(&lx, "frame time must be 0.0001 to 10 seconds (10,000 to 0.1 frames per second)");
        goto done;
    }
    b.n_frames = (int)nf;
    size_t total = (size_t)b.n_frames * (size_t)b.total_channels;
    if ((double)b.n_frames * b.n > 2e8) {
        st = kire_error_set(err, KIRE_ERR_UNSUPPORTED, "%s: %d frames x %d joints is too large", name, b.n_frames, b.n);
        goto done;
    }
    if (b.n_frames > 0 && b.total_channels == 0) {
        st = lerr(&lx, "no joint has CHANNELS: a motion needs at least the root's");
        goto done;
    }
    /* Memory as the file holds it: every value takes at least two bytes ("0 "). */
    if ((double)total > (double)(lx.end - lx.p) / 2 + 1) {
        char what[160];
        snprintf(what, sizeof what, "'Frames: %d' with %d channels is more than the rest of the file holds", b.n_frames,
                 b.total_channels);
        st = lerr(&lx, what);
        goto done;
    }
    values = malloc((total ? total : 1) * sizeof(float));
    if (!values) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory reading %s", name);
        goto done;
    }
    /* One frame a line, exactly the channels' count of numbers on it, and nothing after the last frame. */
    int frame_line = lx.tline;
    for (size_t i = 0; i < total; i++) {
        double v;
        size_t col = i % (size_t)b.total_channels, fr = i / (size_t)b.total_channels + 1;
        int got = next(&lx) && tok_num(&lx, &v);
        char what[200];
        if (got && col == 0 && lx.tline == frame_line) {
            snprintf(what, sizeof what, "frame %zu has more than %d values on its line (one per channel)", fr - 1, b.total_channels);
            st = lerr(&lx, what);
            goto done;
        }
        if (got && col > 0 && lx.tline != frame_line) {
            snprintf(what, sizeof what, "frame %zu has %zu values on its line, the joints' CHANNELS need %d", fr, col,
                     b.total_channels);
            lx.tline = frame_line;
            st = kire_error_set(err, KIRE_ERR_FORMAT, "%s:%d: %s", name, frame_line, what);
            goto done;
        }
        if (!got) {
            snprintf(what, sizeof what, "frame %zu of %d: expected %d channel values", fr, b.n_frames, b.total_channels);
            st = lerr(&lx, what);
            goto done;
        }
        if (col == 0) frame_line = lx.tline;
        values[i] = (float)v;
    }
    if (next(&lx)) {
        char what[200];
        snprintf(what, sizeof what, "more data after the %d frames 'Frames:' gives (a frame line too long, or the count wrong)",
                 b.n_frames);
        st = lerr(&lx, what);
        goto done;
    }
    /* Convert: units -> metres, degrees -> radians, Euler -> quaternions. */
    b.skel.n_joints = b.n;
    double unit = opts && opts->unit > 0 ? opts->unit : kire_bvh_guess_unit(&b.skel);
    kire_skeleton sk;
    if ((st = kire_skeleton_copy(&sk, &b.skel, err))) goto done;
    for (int j = 0; j < sk.n_joints; j++)
        for (int c = 0; c < 3; c++) {
            sk.offset[j][c] = (float)(sk.offset[j][c] * unit);
            sk.end_offset[j][c] = (float)(sk.end_offset[j][c] * unit);
        }
    st = kire_motion_alloc(out, &sk, b.n_frames, ft, err);
    kire_skeleton_free(&sk);
    if (st) goto done;
    out->file_unit = unit;
    const int J = b.n;
    for (int f = 0; f < b.n_frames; f++) {
        const float *v = values + (size_t)f * b.total_channels;
        for (int j = 0; j < J; j++) {
            int axes[6], nr = 0;
            double ang[6];
            float *lp = &out->local_pos[((size_t)f * J + j) * 3];
            for (int c = 0; c < b.skel.n_channels[j]; c++) {
                int code = b.skel.channel[j][c];
                if (code <= KIRE_CH_ZPOS) {
                    lp[code] = (float)(*v * unit);
                } else {
                    axes[nr] = code - KIRE_CH_XROT;
                    ang[nr++] = *v * (M_PI / 180.0);
                }
                v++;
            }
            kire_quat_from_euler(axes, ang, nr, &out->local_rot[((size_t)f * J + j) * 4]);
        }
    }
done:
    free(values);
    kire_skeleton_free(&b.skel);
    if (st) kire_motion_free(out);
    return st;
}

kire_status kire_bvh_read(const char *path, const kire_bvh_read_opts *opts, kire_motion *out, kire_error *err)
{
    memset(out, 0, sizeof *out);
    char *buf;
    size_t n;
    kire_status st = kire_file_read(path, (size_t)1 << 31, "BVH", &buf, &n, err);
    if (st) return st;
    st = kire_bvh_parse(buf, n, path, opts, out, err);
    free(buf);
    return st;
}

/* ---- writing ---- */

static void indent(FILE *f, int d)
{
    for (int i = 0; i < d; i++) fputc('\t', f);
}

static void write_joint(FILE *f, const kire_skeleton *s, int j, int depth, double unit, int *order, int *n_order)
{
    static const char *names[6] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
    order[(*n_order)++] = j;
    indent(f, depth);
    fprintf(f, "%s %s\n", s->parent[j] < 0 ? "ROOT" : "JOINT", s->name[j]);
    indent(f, depth);
    fputs("{\n", f);
    indent(f, depth + 1);
    fprintf(f, "OFFSET %.6f %.6f %.6f\n", s->offset[j][0] / unit, s->offset[j][1] / unit, s->offset[j][2] / unit);
    indent(f, depth + 1);
    fprintf(f, "CHANNELS %d", s->n_channels[j]);
    for (int c = 0; c < s->n_channels[j]; c++) fprintf(f, " %s", names[s->channel[j][c]]);
    fputc('\n', f);
    for (int k = j + 1; k < s->n_joints; k++)
        if (s->parent[k] == j) write_joint(f, s, k, depth + 1, unit, order, n_order);
    if (s->has_end[j]) {
        indent(f, depth + 1);
        fputs("End Site\n", f);
        indent(f, depth + 1);
        fputs("{\n", f);
        indent(f, depth + 2);
        fprintf(f, "OFFSET %.6f %.6f %.6f\n", s->end_offset[j][0] / unit, s->end_offset[j][1] / unit,
                s->end_offset[j][2] / unit);
        indent(f, depth + 1);
        fputs("}\n", f);
    }
    indent(f, depth);
    fputs("}\n", f);
}

kire_status kire_bvh_write_stream(FILE *f, const kire_motion *m, double unit, kire_error *err)
{
    const kire_skeleton *s = &m->skel;
    const int J = s->n_joints;
    if (J < 1 || s->parent[0] >= 0) return kire_error_set(err, KIRE_ERR_ARG, "motion has no root joint");
    for (int j = 1; j < J; j++)
        if (s->parent[j] < 0 || s->parent[j] >= j)
            return kire_error_set(err, KIRE_ERR_ARG, "skeleton joint %d is not after its parent or is a second root", j);
    int *order = malloc((size_t)J * sizeof *order);
    double *prev = malloc((size_t)J * 3 * sizeof *prev);
    unsigned char *have = calloc((size_t)J, 1);
    if (!order || !prev || !have) {
        free(order);
        free(prev);
        free(have);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    }
    int n_order = 0;
    fputs("HIERARCHY\n", f);
    write_joint(f, s, 0, 0, unit, order, &n_order);
    fprintf(f, "MOTION\nFrames: %d\nFrame Time: %.8f\n", m->n_frames, m->frame_time);
    for (int fr = 0; fr < m->n_frames; fr++) {
        int first = 1;
        for (int oi = 0; oi < n_order; oi++) {
            int j = order[oi];
            size_t i = (size_t)fr * J + j;
            int axes[6], nr;
            axes_of(s, j, axes, &nr);
            double ang[3] = {0, 0, 0};
            if (nr > 0) {
                /* Complete the order with missing axes (channels with fewer than 3 rotations). */
                int full[3], nf = 0, used[3] = {0, 0, 0};
                for (int k = 0; k < nr && nf < 3; k++) {
                    full[nf++] = axes[k];
                    used[axes[k]] = 1;
                }
                for (int a = 0; a < 3 && nf < 3; a++)
                    if (!used[a]) full[nf++] = a;
                kire_quat_to_euler(&m->local_rot[i * 4], full, have[j] ? &prev[j * 3] : NULL, ang);
                memcpy(&prev[j * 3], ang, sizeof ang);
                have[j] = 1;
            }
            int ri = 0;
            for (int c = 0; c < s->n_channels[j]; c++) {
                int code = s->channel[j][c];
                double v = code <= KIRE_CH_ZPOS ? m->local_pos[i * 3 + code] / unit : ang[ri++] * (180.0 / M_PI);
                fprintf(f, first ? "%.6f" : " %.6f", v);
                first = 0;
            }
        }
        fputc('\n', f);
    }
    free(order);
    free(prev);
    free(have);
    if (ferror(f)) return kire_error_set(err, KIRE_ERR_IO, "write error (disk full?)");
    return KIRE_OK;
}

kire_status kire_bvh_write(const char *path, const kire_motion *m, const kire_bvh_write_opts *opts, kire_error *err)
{
    double unit = opts && opts->unit > 0 ? opts->unit : (m->file_unit > 0 ? m->file_unit : 1.0);
    kire_atomic_file af;
    kire_status st = kire_atomic_open(&af, path, opts ? opts->overwrite : 0, err);
    if (st) return st;
    st = kire_bvh_write_stream(af.f, m, unit, err);
    if (st) {
        kire_atomic_abort(&af);
        return kire_error_prefix(err, "%s", path);
    }
    return kire_atomic_commit(&af, err);
}
