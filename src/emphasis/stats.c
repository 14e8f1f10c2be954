/* stats.c — the --stats JSON of `kire blocks` / `kire emphasize`. */
#include "kire/emphasis.h"
#include "kire/io.h"

#include <math.h>
#include <stdio.h>

static void jstr(FILE *f, const char *s)
{
    fputc('"', f);
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') fprintf(f, "\\%c", c);
        else if (c < 0x20) fprintf(f, "\\u%04x", c);
        else fputc(c, f);
    }
    fputc('"', f);
}

static void jnum(FILE *f, double v)
{
    if (isfinite(v)) fprintf(f, "%.6g", v);
    else fputs("null", f);
}

static void write_stretches(FILE *f, const kire_penetration *p, int n)
{
    for (int i = 0; i < n; i++)
        fprintf(f, "%s\n   {\"limb_part\": \"%s\", \"body_part\": \"%s\", \"first_frame\": %d, \"last_frame\": %d, "
                   "\"max_depth_mm\": %.1f, \"contact\": %s}",
                i ? "," : "", kire_body_part_names[p[i].limb_part], kire_body_part_names[p[i].body_part], p[i].first, p[i].last,
                p[i].max_depth_m * 1000, p[i].contact ? "true" : "false");
}

/* The penetration pass: counts, and every stretch found before (contacts flagged) and left after. */
static void write_penetration(FILE *f, const kire_emphasis_report *rep)
{
    if (!rep->have_penetration) {
        fputs(",\n\"penetration\": null", f);
        return;
    }
    const kire_penetration_report *p = &rep->penetration;
    fprintf(f, ",\n\"penetration\": {\"frames\": %d, \"frames_in_before\": %d, \"frames_in_after\": %d, ", p->frames,
            p->frames_in_before, p->frames_in_after);
    fputs("\"max_depth_before_mm\": ", f);
    jnum(f, p->max_depth_before_m * 1000);
    fputs(", \"max_depth_after_mm\": ", f);
    jnum(f, p->max_depth_after_m * 1000);
    fprintf(f, ", \"frames_changed\": %d,\n  \"before\": [", p->frames_changed);
    write_stretches(f, p->before, p->n_before);
    fputs("],\n  \"after\": [", f);
    write_stretches(f, p->after, p->n_after);
    fputs("]}", f);
}

kire_status kire_emphasis_write_stats(const char *path, int overwrite, const char *source, const kire_emphasis_opts *o,
                                      const kire_emphasis_report *rep, const kire_emphasis_metrics *m, kire_error *err)
{
    kire_atomic_file af;
    kire_status st = kire_atomic_open(&af, path, overwrite, err);
    if (st) return st;
    FILE *f = af.f;
    const kire_motion *b = &rep->base;
    fprintf(f, "{\n\"format\": \"kire-blocks\",\n\"source\": ");
    jstr(f, source);
    fprintf(f, ",\n\"frames\": %d,\n\"fps\": %.6g,\n\"strength\": %.6g,\n\"hold\": %.6g,\n\"cartoon\": %.6g,\n\"step\": %d,\n",
            b->n_frames, 1.0 / b->frame_time, o->strength, o->hold, o->cartoon, o->step);
    fprintf(f, "\"segmentation\": \"%s\",\n\"ceiling\": %.6g,\n\"max_hand_speed_mps\": %.6g,\n\"max_foot_speed_mps\": %.6g,\n",
            o->blocks.segmentation == KIRE_SEG_SEED ? "seed" : "beats", o->ceiling, o->hand_max_mps, o->foot_max_mps);
    fprintf(f, "\"boundary_pose_error_m\": ");
    jnum(f, m->boundary_pose_error_m);
    fprintf(f, ",\n\"bone_length_change_m\": ");
    jnum(f, m->bone_length_change_m);
    fprintf(f, ",\n\"foot_slide_in_mm_per_frame\": ");
    jnum(f, m->foot_slide_in_mm);
    fprintf(f, ",\n\"foot_slide_out_mm_per_frame\": ");
    jnum(f, m->foot_slide_out_mm);
    fprintf(f, ",\n\"limbs\": {");
    int first = 1;
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_report *lr = &rep->limb[l];
        const kire_limb_metrics *lm = &m->limb[l];
        if (!lr->found) continue;
        fprintf(f, "%s\n \"%s\": {\"joints\": [", first ? "" : ",", kire_limb_names[l]);
        first = 0;
        jstr(f, b->skel.name[lr->limb.root]);
        fputs(", ", f);
        jstr(f, b->skel.name[lr->limb.mid]);
        fputs(", ", f);
        jstr(f, b->skel.name[lr->limb.end]);
        fprintf(f, "], \"relative_to_root\": %s, \"spacing_m\": %.6g, \"still_frames\": %d, \"blocks_count\": %d, "
                   "\"motion_blocks\": %d,\n  \"median_peak_in\": ",
                lr->is_hand ? "true" : "false", lr->spacing_m, lr->still_frames, lm->n_blocks, lm->n_motion_blocks);
        jnum(f, lm->median_peak_in);
        fputs(", \"median_peak_out\": ", f);
        jnum(f, lm->median_peak_out);
        fputs(", \"median_cover25_in\": ", f);
        jnum(f, lm->median_cover25_in);
        fputs(", \"median_cover25_out\": ", f);
        jnum(f, lm->median_cover25_out);
        fputs(", \"max_path_deviation_mm\": ", f);
        jnum(f, lm->max_path_dev_mm);
        fputs(", \"p95_path_deviation_mm\": ", f);
        jnum(f, lm->p95_path_dev_mm);
        fprintf(f, ",\n  \"blocks_retimed\": %d, \"blocks_eased\": %d, \"blocks_over_ceiling\": %d, \"peak_speed_in_mps\": ",
                lr->n_retimed, lr->n_limited, lm->n_over_ceiling);
        jnum(f, lm->peak_speed_in);
        fputs(", \"peak_speed_out_mps\": ", f);
        jnum(f, lm->peak_speed_out);
        fprintf(f, ",\n  \"movements\": {\"count\": %d, \"median_peak_in\": ", lm->n_movements);
        jnum(f, lm->movement_peak_in);
        fputs(", \"median_peak_out\": ", f);
        jnum(f, lm->movement_peak_out);
        fputs("}", f);
        fputs(", \"reconstruction_rms_mm\": ", f);
        jnum(f, lm->reconstruction_rms_mm);
        fputs(",\n  \"blocks\": [", f);
        const kire_blocks *bl = &lr->blocks;
        for (int k = 0; k < bl->n_blocks; k++) {
            const kire_block_metrics *bm = lm->block ? &lm->block[k] : NULL;
            fprintf(f, "%s\n   {\"first_frame\": %d, \"last_frame\": %d", k ? "," : "", bl->cp_frame[bl->block_first[k]],
                    bl->cp_frame[bl->block_last[k]]);
            if (bm) {
                fputs(", \"peak_in\": ", f);
                jnum(f, bm->peak_in);
                fputs(", \"peak_out\": ", f);
                jnum(f, bm->peak_out);
                fputs(", \"cover25_in\": ", f);
                jnum(f, bm->cover25_in);
                fputs(", \"cover25_out\": ", f);
                jnum(f, bm->cover25_out);
                fputs(", \"path_deviation_mm\": ", f);
                jnum(f, bm->path_dev_mm);
            }
            fputs(", \"control_points\": [", f);
            for (int i = bl->block_first[k]; i <= bl->block_last[k]; i++)
                fprintf(f, "%s{\"frame\": %d, \"new_frame\": %.3f, \"boundary\": %s, \"pos\": [%.5f, %.5f, %.5f]}",
                        i > bl->block_first[k] ? ", " : "", bl->cp_frame[i], lr->cp_new_frame ? lr->cp_new_frame[i] : bl->cp_frame[i],
                        bl->cp_boundary[i] ? "true" : "false", bl->cp_pos[i][0], bl->cp_pos[i][1], bl->cp_pos[i][2]);
            fputs("]}", f);
        }
        fputs("]}", f);
    }
    fputs("\n}", f);
    write_penetration(f, rep);
    fputs("\n}\n", f);
    return kire_atomic_commit(&af, err);
}
