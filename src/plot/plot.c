/*
 * plot.c — pictures of motion blocks and emphasis with cairo (the only
 * module that uses it): Fig. 3 of the seed paper (control points by block,
 * boundaries, frames where blocks start and end) and Fig. 4 (control-point
 * frames before and after emphasis, speed before and after).
 */
#include "kire/emphasis.h"
#include "kire/io.h"

#include <cairo.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define W 1600
#define H 1120

static const double palette[8][3] = {{0.12, 0.47, 0.71}, {1.00, 0.50, 0.05}, {0.17, 0.63, 0.17}, {0.84, 0.15, 0.16},
                                     {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.09, 0.75, 0.81}};

static void text(cairo_t *cr, double x, double y, double size, const char *s)
{
    cairo_set_font_size(cr, size);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
}

static void fk_traj(const kire_motion *m, const kire_limb_report *lr, float *wp, float *wr, float *traj)
{
    kire_motion_fk(m, wp, wr); /* both buffers given: it cannot fail */
    kire_limb_trajectory(m, wp, &lr->limb, lr->is_hand, traj);
}

/* Fig. 3 panel: the trajectory on its two widest axes, control points coloured by block. */
static void panel_blocks(cairo_t *cr, double x0, double y0, double w, double h, const char *name,
                         const kire_limb_report *lr, const float *traj_all, int w0, int F)
{
    const float *traj = traj_all + (size_t)w0 * 3; /* the window [w0, w0 + F) */
    cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
    cairo_rectangle(cr, x0, y0, w, h);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    char buf[160];
    int nb = 0, nc = 0;
    for (int k = 0; k < lr->blocks.n_blocks; k++) {
        int a0 = lr->blocks.cp_frame[lr->blocks.block_first[k]], a1 = lr->blocks.cp_frame[lr->blocks.block_last[k]];
        nb += a1 >= w0 && a0 < w0 + F;
    }
    for (int i = 0; i < lr->blocks.n_cp; i++) nc += lr->blocks.cp_frame[i] >= w0 && lr->blocks.cp_frame[i] < w0 + F;
    snprintf(buf, sizeof buf, "%s: %d blocks, %d control points", name, nb, nc);
    text(cr, x0 + 8, y0 + 18, 14, buf);
    /* the two axes with the largest spread */
    double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
    for (int f = 0; f < F; f++)
        for (int c = 0; c < 3; c++) {
            lo[c] = fmin(lo[c], traj[f * 3 + c]);
            hi[c] = fmax(hi[c], traj[f * 3 + c]);
        }
    int ax[3] = {0, 1, 2};
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (hi[ax[j]] - lo[ax[j]] > hi[ax[i]] - lo[ax[i]]) {
                int t = ax[i];
                ax[i] = ax[j];
                ax[j] = t;
            }
    int a = ax[0] < ax[1] ? ax[0] : ax[1], b = ax[0] < ax[1] ? ax[1] : ax[0];
    static const char *an[3] = {"X", "Y", "Z"};
    snprintf(buf, sizeof buf, "%s (right) / %s (up), %s", an[a], an[b], lr->is_hand ? "relative to the shoulder" : "world");
    cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
    text(cr, x0 + 8, y0 + h - 8, 11, buf);
    double span = fmax(hi[a] - lo[a], hi[b] - lo[b]);
    if (span < 1e-6) span = 1;
    double sc = fmin(w - 40, h - 60) / span, cx = x0 + w / 2, cy = y0 + h / 2 + 5;
    double ma = 0.5 * (lo[a] + hi[a]), mb = 0.5 * (lo[b] + hi[b]);
#define PX(p) (cx + ((p)[a] - ma) * sc)
#define PY(p) (cy - ((p)[b] - mb) * sc)
    cairo_set_source_rgba(cr, 0.5, 0.5, 0.5, 0.5);
    cairo_set_line_width(cr, 0.8);
    for (int f = 0; f < F; f++) {
        if (f == 0) cairo_move_to(cr, PX(&traj[0]), PY(&traj[0]));
        else cairo_line_to(cr, PX(&traj[f * 3]), PY(&traj[f * 3]));
    }
    cairo_stroke(cr);
    const kire_blocks *bl = &lr->blocks;
    for (int k = 0; k < bl->n_blocks; k++) {
        const double *c = palette[k % 8];
        for (int i = bl->block_first[k]; i <= bl->block_last[k]; i++) {
            const float *p = bl->cp_pos[i];
            if (bl->cp_frame[i] < w0 || bl->cp_frame[i] >= w0 + F) continue;
            cairo_set_source_rgb(cr, c[0], c[1], c[2]);
            cairo_arc(cr, PX(p), PY(p), bl->cp_boundary[i] ? 4.5 : 2.5, 0, 2 * M_PI);
            cairo_fill(cr);
            if (bl->cp_boundary[i]) {
                cairo_set_source_rgb(cr, 0, 0, 0);
                cairo_set_line_width(cr, 1.2);
                cairo_arc(cr, PX(p), PY(p), 4.5, 0, 2 * M_PI);
                cairo_stroke(cr);
            }
        }
    }
#undef PX
#undef PY
}

static cairo_status_t write_cb(void *closure, const unsigned char *data, unsigned int len)
{
    return fwrite(data, 1, len, (FILE *)closure) == len ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

/* Penetration over time, under the speed curves: where any limb was in the
 * body or the floor deeper than a touch, before the pass (orange) and after
 * it (red, normally none), on the frames [w0, w0 + span). */
static void draw_penetration(cairo_t *cr, const kire_emphasis_report *rep, int w0, int span, double x0, double sx, double y1)
{
    if (!rep->have_penetration) return;
    const kire_penetration_report *p = &rep->penetration;
    for (int pass = 0; pass < 2; pass++) {
        const kire_penetration *list = pass ? p->after : p->before;
        int n = pass ? p->n_after : p->n_before;
        if (pass) cairo_set_source_rgba(cr, 0.85, 0.0, 0.0, 0.9);
        else cairo_set_source_rgba(cr, 1.0, 0.55, 0.0, 0.6);
        for (int i = 0; i < n; i++) {
            if (list[i].contact) continue;
            double a = fmax(list[i].first - w0, 0), b = fmin(list[i].last - w0 + 1, span);
            if (b <= a) continue;
            cairo_rectangle(cr, x0 + a * sx, y1 - 10 + pass * 5, fmax((b - a) * sx, 1.5), 5);
            cairo_fill(cr);
        }
    }
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    char buf[120];
    snprintf(buf, sizeof buf, "limb in the body or the floor: %d frames before (orange), %d after (red)", p->frames_in_before,
             p->frames_in_after);
    text(cr, x0 + 4, y1 - 14, 10, buf);
}

kire_status kire_plot_blocks(const char *png_path, int overwrite, const char *title, const kire_emphasis_report *rep,
                             const kire_motion *out, const kire_plot_thumb *thumbs, int n_thumbs, kire_error *err)
{
    const kire_motion *in = &rep->base;
    const int J = in->skel.n_joints, F = in->n_frames;
    if (out->n_frames != F) return kire_error_set(err, KIRE_ERR_ARG, "plot needs the output on the input's frames");
    kire_atomic_file af;
    kire_status st = kire_atomic_open(&af, png_path, overwrite, err);
    if (st) return st;
    float *wp = malloc((size_t)F * J * 3 * sizeof(float)), *ti = malloc((size_t)F * 3 * sizeof(float)),
          *to = malloc((size_t)F * 3 * sizeof(float)), *wr = malloc((size_t)F * J * 4 * sizeof(float));
    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(surf);
    if (!wp || !ti || !to || !wr || cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for the plot");
        goto done;
    }
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, 20, 28, 20, title ? title : "Kire motion blocks");
    /* The window shown: 8 s (or the clip) holding the most right-hand control points. */
    int l4 = rep->limb[KIRE_LIMB_RIGHT_HAND].found ? KIRE_LIMB_RIGHT_HAND : 0;
    while (l4 < KIRE_LIMB_COUNT && !rep->limb[l4].found) l4++;
    int span = (int)fmin(F, lround(8.0 / in->frame_time)), w0 = 0;
    if (l4 < KIRE_LIMB_COUNT && span < F) {
        const kire_blocks *bl = &rep->limb[l4].blocks;
        int best = -1;
        for (int a = 0, i = 0, j = 0; a + span <= F; a += (int)fmax(1, span / 16)) {
            while (i < bl->n_cp && bl->cp_frame[i] < a) i++;
            while (j < bl->n_cp && bl->cp_frame[j] < a + span) j++;
            if (j - i > best) {
                best = j - i;
                w0 = a;
            }
        }
    }
    /* Fig. 3: one panel per limb. */
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_report *lr = &rep->limb[l];
        if (!lr->found) continue;
        fk_traj(in, lr, wp, wr, ti);
        panel_blocks(cr, 20 + l * 395, 45, 380, 400, kire_limb_names[l], lr, ti, w0, span);
    }
    /* Thumbnails of frames where the right hand's blocks start and end. */
    double ty = 455;
    if (n_thumbs > 0) {
        int nt = n_thumbs > 10 ? 10 : n_thumbs;
        for (int i = 0; i < nt; i++) {
            const kire_image *im = thumbs[i].image;
            if (!im || !im->data) continue;
            double tw = 150, th = tw * im->height / (double)im->width;
            if (th > 110) {
                th = 110;
                tw = th * im->width / (double)im->height;
            }
            cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, im->width, im->height);
            unsigned char *d = cairo_image_surface_get_data(s);
            int stride = cairo_image_surface_get_stride(s);
            cairo_surface_flush(s);
            for (int r = 0; r < im->height; r++)
                for (int c = 0; c < im->width; c++) {
                    const uint8_t *p = im->data + (size_t)r * im->stride + 3 * (size_t)c;
                    uint32_t v = (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2];
                    memcpy(d + (size_t)r * stride + 4 * (size_t)c, &v, 4);
                }
            cairo_surface_mark_dirty(s);
            double x = 20 + i * 157;
            cairo_save(cr);
            cairo_translate(cr, x, ty);
            cairo_scale(cr, tw / im->width, th / im->height);
            cairo_set_source_surface(cr, s, 0, 0);
            cairo_paint(cr);
            cairo_restore(cr);
            cairo_surface_destroy(s);
            char buf[32];
            snprintf(buf, sizeof buf, "frame %d", thumbs[i].frame);
            cairo_set_source_rgb(cr, 0, 0, 0);
            text(cr, x, ty + th + 13, 11, buf);
        }
        ty += 135;
    }
    /* Fig. 4: the right hand (else the first limb found): control-point frames and speed. */
    if (l4 < KIRE_LIMB_COUNT) {
        const kire_limb_report *lr = &rep->limb[l4];
        fk_traj(in, lr, wp, wr, ti);
        fk_traj(out, lr, wp, wr, to);
        double x0 = 60, x1 = W - 30, y0 = ty + 10, y1 = H - 40;
        double sx = (x1 - x0) / fmax(span - 1, 1);
        char buf[200];
        snprintf(buf, sizeof buf, "%s, %.1f s to %.1f s: control-point frames before (top) and after emphasis, "
                                  "speed before (grey) and after (red)",
                 kire_limb_names[l4], w0 * in->frame_time, (w0 + span) * in->frame_time);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text(cr, x0, y0 + 4, 14, buf);
        double rb = y0 + 30, ra = y0 + 80, sy0 = y0 + 110;
        cairo_set_line_width(cr, 0.8);
        const kire_blocks *bl = &lr->blocks;
        for (int k = 0; k < bl->n_blocks; k++) {
            const double *c = palette[k % 8];
            for (int i = bl->block_first[k]; i <= bl->block_last[k]; i++) {
                double fb = bl->cp_frame[i] - w0, fa = (lr->cp_new_frame ? lr->cp_new_frame[i] : bl->cp_frame[i]) - w0;
                if (fb < 0 || fb >= span) continue;
                cairo_set_source_rgba(cr, c[0], c[1], c[2], 0.5);
                cairo_move_to(cr, x0 + fb * sx, rb);
                cairo_line_to(cr, x0 + fa * sx, ra);
                cairo_stroke(cr);
                double r = bl->cp_boundary[i] ? 4 : 2.5;
                cairo_set_source_rgb(cr, bl->cp_boundary[i] ? 0 : c[0], bl->cp_boundary[i] ? 0 : c[1], bl->cp_boundary[i] ? 0 : c[2]);
                cairo_arc(cr, x0 + fb * sx, rb, r, 0, 2 * M_PI);
                cairo_fill(cr);
                cairo_arc(cr, x0 + fa * sx, ra, r, 0, 2 * M_PI);
                cairo_fill(cr);
                if (bl->cp_boundary[i]) {
                    cairo_set_source_rgba(cr, 0, 0, 0, 0.15);
                    cairo_move_to(cr, x0 + fb * sx, ra + 10);
                    cairo_line_to(cr, x0 + fb * sx, y1);
                    cairo_stroke(cr);
                }
            }
        }
        cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
        text(cr, 8, rb + 4, 11, "before");
        text(cr, 8, ra + 4, 11, "after");
        /* Speeds (m/s) */
        double vmax = 1e-6;
        for (int f = 1; f + 1 < span; f++)
            for (int e = 0; e < 2; e++) {
                const float *x = (e ? to : ti) + (size_t)w0 * 3;
                double v = sqrt(pow(x[(f + 1) * 3] - x[(f - 1) * 3], 2) + pow(x[(f + 1) * 3 + 1] - x[(f - 1) * 3 + 1], 2) +
                                pow(x[(f + 1) * 3 + 2] - x[(f - 1) * 3 + 2], 2)) / (2 * in->frame_time);
                vmax = fmax(vmax, v);
            }
        double sh = y1 - sy0;
        for (int e = 0; e < 2; e++) {
            const float *x = (e ? to : ti) + (size_t)w0 * 3;
            if (e) cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
            else cairo_set_source_rgb(cr, 0.55, 0.55, 0.55);
            cairo_set_line_width(cr, e ? 1.6 : 1.2);
            for (int f = 1; f + 1 < span; f++) {
                double v = sqrt(pow(x[(f + 1) * 3] - x[(f - 1) * 3], 2) + pow(x[(f + 1) * 3 + 1] - x[(f - 1) * 3 + 1], 2) +
                                pow(x[(f + 1) * 3 + 2] - x[(f - 1) * 3 + 2], 2)) / (2 * in->frame_time);
                double px = x0 + f * sx, py = y1 - v / vmax * sh;
                if (f == 1) cairo_move_to(cr, px, py);
                else cairo_line_to(cr, px, py);
            }
            cairo_stroke(cr);
        }
        draw_penetration(cr, rep, w0, span, x0, sx, y1);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_line_width(cr, 1);
        cairo_move_to(cr, x0, y1);
        cairo_line_to(cr, x1, y1);
        cairo_stroke(cr);
        snprintf(buf, sizeof buf, "%.2f m/s", vmax);
        text(cr, 8, sy0 + 10, 11, buf);
        text(cr, 8, y1 + 4, 11, "0");
        for (double t = ceil(w0 * in->frame_time); t <= (w0 + span) * in->frame_time + 1e-9; t += 1.0) {
            snprintf(buf, sizeof buf, "%.0f s", t);
            text(cr, x0 + (t / in->frame_time - w0) * sx - 8, y1 + 18, 11, buf);
        }
    }
    cairo_surface_flush(surf);
    if (cairo_surface_write_to_png_stream(surf, write_cb, af.f) != CAIRO_STATUS_SUCCESS)
        st = kire_error_set(err, KIRE_ERR_IO, "cannot write %s", png_path);
done:
    if (cr) cairo_destroy(cr);
    if (surf) cairo_surface_destroy(surf);
    free(wp);
    free(wr);
    free(ti);
    free(to);
    if (st) kire_atomic_abort(&af);
    else st = kire_atomic_commit(&af, err);
    return st;
}
