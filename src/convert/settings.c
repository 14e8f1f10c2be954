/*
 * settings.c — every setting of kire_convert_opts by name, from one table:
 * the CLI's options, a binding's (Python ctypes, the Blender add-on) and a
 * settings file's keys are the same words with the same checks.
 */
#include "kire/convert.h"
#include "kire/error.h"
#include "kire/json.h"

#include <math.h>
#include <stdio.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

typedef enum kind {
    K_DOUBLE,   /* a number in [lo, hi] into a double */
    K_INT,      /* a whole number in [lo, hi] into an int */
    K_CHOICE,   /* one of choices[] into an int: its value */
    K_SWITCH,   /* no value: the int at off becomes lo */
    K_STRING,   /* the value itself (kept by pointer) */
    K_SPECIAL   /* its own function */
} kind;

typedef struct choice {
    const char *word;
    int value;
} choice;

typedef struct entry {
    kire_convert_option info;
    kind kind;
    size_t off;                 /* offsetof(kire_convert_opts, ...) */
    double lo, hi;              /* K_DOUBLE/K_INT range; K_SWITCH: the value set */
    double scale;               /* K_DOUBLE: stored value = given * scale (0: 1) */
    const choice *choices;      /* K_CHOICE, NULL-terminated */
    int emphasis;               /* 1: giving it turns emphasis on */
    const char *range_msg;      /* "must be ..." for an out-of-range value */
    kire_status (*special)(kire_convert_opts *o, const char *value, kire_error *err);
} entry;

#define OFF(f) offsetof(kire_convert_opts, f)
#define G_TRACK KIRE_OPTS_TRACK
#define G_FIT KIRE_OPTS_FIT
#define G_OUT KIRE_OPTS_OUTPUT
#define G_MMD KIRE_OPTS_MMD
#define G_EMPH KIRE_OPTS_EMPHASIS

static const choice models[] = {{"lite", KIRE_POSE_LITE}, {"full", KIRE_POSE_FULL}, {"heavy", KIRE_POSE_HEAVY}, {NULL, 0}};
static const choice backends[] = {{"auto", KIRE_NN_AUTO}, {"xnnpack", KIRE_NN_XNNPACK}, {"reference", KIRE_NN_REFERENCE}, {NULL, 0}};
static const choice looks[] = {{"once", KIRE_POSE_LOOK_ONCE}, {"mirror", KIRE_POSE_LOOK_MIRROR}, {"detector", KIRE_POSE_LOOK_DETECTOR}, {NULL, 0}};
static const choice formats[] = {{"bvh", KIRE_FORMAT_BVH}, {"vmd", KIRE_FORMAT_VMD}, {NULL, 0}};
static const choice keys[] = {{"every", KIRE_VMD_KEYS_EVERY_FRAME}, {"blocks", KIRE_VMD_KEYS_BLOCKS}, {NULL, 0}};
static const choice estimators[] = {{"blazepose", KIRE_ESTIMATOR_BLAZEPOSE}, {"silhouette", KIRE_ESTIMATOR_SILHOUETTE}, {NULL, 0}};
static const choice silhouettes[] = {{"mask", KIRE_SILHOUETTE_MASK}, {"background", KIRE_SILHOUETTE_BACKGROUND}, {NULL, 0}};
static const choice segmentations[] = {{"beats", KIRE_SEG_BEATS}, {"seed", KIRE_SEG_SEED}, {NULL, 0}};

static kire_status set_smooth(kire_convert_opts *o, const char *v, kire_error *err);
static kire_status set_units(kire_convert_opts *o, const char *v, kire_error *err);
static kire_status set_preset(kire_convert_opts *o, const char *v, kire_error *err);
static kire_status set_body(kire_convert_opts *o, const char *v, kire_error *err);
static kire_status set_step(kire_convert_opts *o, const char *v, kire_error *err);
static kire_status set_ceiling(kire_convert_opts *o, const char *v, kire_error *err);

static const entry table[] = {
    /* ---- tracking (landmarks, convert, blocks) ---- */
    {{"model", "lite|full|heavy", G_TRACK, "pose model (default full)"}, .kind = K_CHOICE, .off = OFF(track.pose.model), .choices = models},
    {{"start", "S", G_TRACK, "process the clip from S seconds"}, .kind = K_DOUBLE, .off = OFF(track.start), .lo = 0, .hi = 1e6,
     .range_msg = "bad time value (seconds, 0 or more)"},
    {{"end", "S", G_TRACK, "process the clip up to S seconds"}, .kind = K_DOUBLE, .off = OFF(track.end), .lo = 0, .hi = 1e6,
     .range_msg = "bad time value (seconds, 0 or more)"},
    {{"timestep", "MS", G_TRACK, "feed the smoothing filters a fixed step (milliseconds)"}, .kind = K_DOUBLE, .off = OFF(track.fixed_timestep), .lo = 0, .hi = 1e6, .scale = 0.001, .range_msg = "bad time value (milliseconds, 0 or more)"},
    {{"models", "DIR", G_TRACK, "folder with the BlazePose models"}, .kind = K_STRING, .off = OFF(track.pose.model_dir)},
    {{"threads", "N", G_TRACK, "at most N CPU threads for inference"}, .kind = K_INT, .off = OFF(track.pose.threads), .lo = 1, .hi = 256,
     .range_msg = "needs a whole number 1..256"},
    {{"backend", "auto|xnnpack|reference", G_TRACK, "inference kernels"}, .kind = K_CHOICE, .off = OFF(track.pose.backend), .choices = backends},
    {{"second-look", "once|mirror|detector", G_TRACK, "run the landmark model again on the mirrored or the detector's crop and average"},
     .kind = K_CHOICE, .off = OFF(track.pose.second_look), .choices = looks},
    {{"static", NULL, G_TRACK, "detect on every frame, no tracking or smoothing"}, .kind = K_SWITCH, .off = OFF(track.pose.static_image_mode), .lo = 1},
    {{"estimator", "blazepose|silhouette", G_TRACK, "feature points from BlazePose, or the seed's silhouette method"}, .kind = K_CHOICE,
     .off = OFF(track.estimator), .choices = estimators},
    {{"silhouette", "mask|background", G_TRACK, "silhouette estimator: BlazePose's mask, or the clip's background subtracted"},
     .kind = K_CHOICE, .off = OFF(track.silhouette), .choices = silhouettes},
    {{"seed-points", "FILE.json", G_TRACK, "silhouette estimator: the five points' pixels in the first frame"}, .kind = K_STRING,
     .off = OFF(track.seed_points)},
    {{"body-height", "M", G_TRACK, "silhouette estimator: the person's height in metres (default 1.70)"}, .kind = K_DOUBLE,
     .off = OFF(track.body_height), .lo = 0.5, .hi = 3, .range_msg = "needs metres, 0.5..3"},
    /* ---- fit and outputs (convert) ---- */
    {{"fov", "DEG", G_FIT, "camera field of view across the longer image side"}, .kind = K_DOUBLE, .off = OFF(fit.fov_deg), .lo = 10, .hi = 170,
     .range_msg = "needs degrees between 10 and 170"},
    {{"fps", "N", G_FIT, "output frame rate (default: the video's)"}, .kind = K_DOUBLE, .off = OFF(fit.fps), .lo = 1, .hi = 240, .range_msg = "needs 1..240"},
    {{"per-frame", NULL, G_FIT, "fit each frame on its own"}, .kind = K_SWITCH, .off = OFF(fit.solver), .lo = KIRE_FIT_PER_FRAME},
    {{"trim", NULL, G_FIT, "only the frames from the first to the last with a person"}, .kind = K_SWITCH, .off = OFF(fit.trim), .lo = 1},
    {{"no-contacts", NULL, G_FIT, "do not plant the feet"}, .kind = K_SWITCH, .off = OFF(fit.contacts), .lo = 0},
    {{"no-upright", NULL, G_FIT, "keep BlazePose's lean"}, .kind = K_SWITCH, .off = OFF(fit.upright), .lo = 0},
    {{"smooth", "LO:HI", G_FIT, "smoothing cutoffs (Hz) of a still and of a fast point"}, .kind = K_SPECIAL, .special = set_smooth},
    {{"max-gap", "S", G_FIT, "bridge a stretch without the person up to S seconds; hold the pose through longer ones"},
     .kind = K_DOUBLE, .off = OFF(fit.max_gap), .lo = 0, .hi = 1e6, .range_msg = "needs seconds, 0 or more"},
    {{"reproj-weight", "W", G_FIT, "0..1: how far points move onto the image landmarks"}, .kind = K_DOUBLE, .off = OFF(fit.reproj_weight), .lo = 0, .hi = 1,
     .range_msg = "needs 0..1"},
    {{"units", "cm|m", G_FIT, "BVH length unit"}, .kind = K_SPECIAL, .special = set_units},
    {{"format", "bvh|vmd", G_FIT, "output format (default: from the extension)"}, .kind = K_CHOICE, .off = OFF(format), .choices = formats},
    {{"in-place", NULL, G_FIT, "keep the hips over the origin"}, .kind = K_SWITCH, .off = OFF(in_place), .lo = 1},
    {{"overlay", "OUT.mp4", G_OUT, "also write the video with the fitted skeleton drawn on it"}, .kind = K_STRING, .off = OFF(overlay_out)},
    {{"landmarks", "OUT.json", G_OUT, "also write the landmarks"}, .kind = K_STRING, .off = OFF(landmarks_out)},
    /* ---- MikuMikuDance ---- */
    {{"pmx", "MODEL", G_MMD, "the model the VMD is for (.pmx or .pmd)"}, .kind = K_STRING, .off = OFF(mmd_model)},
    {{"mmd-scale", "M", G_MMD, "VMD: metres per MMD unit"}, .kind = K_DOUBLE, .off = OFF(mmd.scale), .lo = 0.001, .hi = 10,
     .range_msg = "needs metres per MMD unit (e.g. 0.08)"},
    {{"fk-legs", NULL, G_MMD, "VMD: legs as FK keys, leg IK turned off"}, .kind = K_SWITCH, .off = OFF(mmd.fk_legs), .lo = 1},
    {{"keys", "every|blocks", G_MMD, "VMD: a key every frame, or keyframes at the control points"}, .kind = K_CHOICE, .off = OFF(vmd_keys),
     .choices = keys},
    /* ---- emphasis ---- */
    {{"strength", "S", G_EMPH, "snap toward each block's start: 0 none, 1 default, up to 3"}, .kind = K_DOUBLE, .off = OFF(emphasis.strength), .lo = 0, .hi = 3, .emphasis = 1, .range_msg = "must be between 0 and 3"},
    {{"emphasis", "S", G_EMPH, "the same as strength"}, .kind = K_DOUBLE, .off = OFF(emphasis.strength), .lo = 0, .hi = 3, .emphasis = 1,
     .range_msg = "must be between 0 and 3"},
    {{"preset", "NAME", G_EMPH, "none, subtle, default, anime, snappy, cartoon"}, .kind = K_SPECIAL, .emphasis = 1, .special = set_preset},
    {{"hold", "H", G_EMPH, "stretch the stops by H of their length"}, .kind = K_DOUBLE, .off = OFF(emphasis.hold), .lo = 0, .hi = 4, .emphasis = 1,
     .range_msg = "must be between 0 and 4"},
    {{"cartoon", "A", G_EMPH, "anticipation and follow-through amount"}, .kind = K_DOUBLE, .off = OFF(emphasis.cartoon), .lo = 0, .hi = 10, .emphasis = 1,
     .range_msg = "must be between 0 and 10"},
    {{"step", "1|2|3", G_EMPH, "every frame, on twos, on threes"}, .kind = K_SPECIAL, .emphasis = 1, .special = set_step},
    {{"spacing", "F", G_EMPH, "segmentation sample spacing (fraction of limb length)"}, .kind = K_DOUBLE, .off = OFF(emphasis.blocks.spacing), .lo = 1e-9, .hi = 1, .emphasis = 1, .range_msg = "is a fraction of the limb length (0..1)"},
    {{"still", "SEC", G_EMPH, "segmentation still time"}, .kind = K_DOUBLE, .off = OFF(emphasis.blocks.still_seconds), .lo = 1e-9, .hi = 5, .emphasis = 1,
     .range_msg = "needs seconds (0..5)"},
    {{"segmentation", "beats|seed", G_EMPH, "blocks also at the beats, or the paper's rules alone"}, .kind = K_CHOICE, .off = OFF(emphasis.blocks.segmentation), .choices = segmentations, .emphasis = 1},
    {{"ceiling", "X", G_EMPH, "a re-timed block's peak speed at most X times the input's (0 off)"}, .kind = K_SPECIAL, .emphasis = 1,
     .special = set_ceiling},
    {{"max-hand-speed", "V", G_EMPH, "hands at most V m/s"}, .kind = K_DOUBLE, .off = OFF(emphasis.hand_max_mps), .lo = 1e-9, .hi = 100, .emphasis = 1,
     .range_msg = "is in m/s (0..100)"},
    {{"max-foot-speed", "V", G_EMPH, "feet at most V m/s"}, .kind = K_DOUBLE, .off = OFF(emphasis.foot_max_mps), .lo = 1e-9, .hi = 100, .emphasis = 1,
     .range_msg = "is in m/s (0..100)"},
    {{"limbs", "SPEC", G_EMPH, "joints of unusual skeletons: left_hand=A,B,C;..."}, .kind = K_STRING, .off = OFF(emphasis.limbs)},
    {{"body", "slim|average|broad|FILE.json", G_EMPH, "the collision body"}, .kind = K_SPECIAL, .special = set_body},
    {{"no-penetration", NULL, G_EMPH, "do not push limbs out of the body"}, .kind = K_SWITCH, .off = OFF(emphasis.penetration), .lo = 0},
};
enum { N_ENTRIES = sizeof table / sizeof table[0] };

static const entry *find(const char *name)
{
    if (!name) return NULL;
    while (*name == '-') name++;
    for (int i = 0; i < N_ENTRIES; i++)
        if (!strcmp(table[i].info.name, name)) return &table[i];
    return NULL;
}

const kire_convert_option *kire_convert_option_at(int i) { return i >= 0 && i < N_ENTRIES ? &table[i].info : NULL; }

const kire_convert_option *kire_convert_option_find(const char *name)
{
    const entry *e = find(name);
    return e ? &e->info : NULL;
}

/* A finite number, the whole text of s. */
static int number(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end || !isfinite(v)) return 0;
    *out = v;
    return 1;
}

static kire_status set_choice(const entry *e, kire_convert_opts *o, const char *v, kire_error *err)
{
    for (const choice *c = e->choices; c->word; c++)
        if (!strcmp(c->word, v)) {
            *(int *)((char *)o + e->off) = c->value;
            return KIRE_OK;
        }
    return kire_error_set(err, KIRE_ERR_ARG, "--%s must be %s, not '%s'", e->info.name, e->info.value, v);
}

static kire_status set_number(const entry *e, kire_convert_opts *o, const char *v, kire_error *err)
{
    double d;
    if (!number(v, &d)) return kire_error_set(err, KIRE_ERR_ARG, "--%s needs a number, not '%s'", e->info.name, v);
    if (!(d >= e->lo && d <= e->hi) || (e->kind == K_INT && d != floor(d)))
        return kire_error_set(err, KIRE_ERR_ARG, "--%s %s, not '%s'", e->info.name, e->range_msg, v);
    if (e->kind == K_INT) *(int *)((char *)o + e->off) = (int)d;
    else *(double *)((char *)o + e->off) = d * (e->scale > 0 ? e->scale : 1);
    return KIRE_OK;
}

kire_status kire_convert_opts_set(kire_convert_opts *o, const char *name, const char *value, kire_error *err)
{
    const entry *e = find(name);
    if (!e) return kire_error_set(err, KIRE_ERR_ARG, "unknown setting '%s' (kire --help lists them)", name ? name : "(null)");
    if (e->kind == K_SWITCH) {
        if (value && *value && strcmp(value, "1") && strcmp(value, "true"))
            return kire_error_set(err, KIRE_ERR_ARG, "--%s takes no value (it is a switch), not '%s'", e->info.name, value);
        *(int *)((char *)o + e->off) = (int)e->lo;
        return KIRE_OK;
    }
    if (!value) return kire_error_set(err, KIRE_ERR_ARG, "option --%s needs a value (%s)", e->info.name, e->info.value);
    kire_status st;
    switch (e->kind) {
    case K_CHOICE: st = set_choice(e, o, value, err); break;
    case K_DOUBLE:
    case K_INT: st = set_number(e, o, value, err); break;
    case K_STRING: *(const char **)((char *)o + e->off) = value; st = KIRE_OK; break;
    default: st = e->special(o, value, err); break;
    }
    if (!st && e->emphasis) o->emphasize = 1;
    return st;
}

kire_status kire_convert_opts_alloc(kire_convert_opts **out, kire_error *err)
{
    *out = malloc(sizeof **out);
    if (!*out) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    kire_convert_opts_default(*out);
    return KIRE_OK;
}

void kire_convert_opts_free(kire_convert_opts *o) { free(o); }

void kire_convert_opts_progress(kire_convert_opts *o, kire_progress_fn fn, void *user)
{
    o->track.progress = fn;
    o->track.progress_user = user;
}

/* ---- the settings with rules of their own ---- */

static kire_status set_smooth(kire_convert_opts *o, const char *v, kire_error *err)
{
    double lo, hi;
    char *mid, *end;
    lo = strtod(v, &mid);
    if (mid == v || *mid != ':' || (hi = strtod(mid + 1, &end), end == mid + 1 || *end) || !(lo > 0 && hi >= lo && hi <= 30))
        return kire_error_set(err, KIRE_ERR_ARG, "--smooth needs LO:HI cutoffs in Hz (0 < LO <= HI <= 30), not '%s'", v);
    o->fit.smooth_min_hz = lo;
    o->fit.smooth_max_hz = hi;
    return KIRE_OK;
}

static kire_status set_units(kire_convert_opts *o, const char *v, kire_error *err)
{
    if (!strcmp(v, "cm")) o->bvh_unit = 0.01;
    else if (!strcmp(v, "m")) o->bvh_unit = 1.0;
    else return kire_error_set(err, KIRE_ERR_ARG, "--units must be cm or m, not '%s'", v);
    return KIRE_OK;
}

/* A preset sets strength, holds, cartoon and steps only: the rest stays as set. */
static kire_status set_preset(kire_convert_opts *o, const char *v, kire_error *err)
{
    kire_emphasis_opts keep = o->emphasis;
    kire_status st = kire_emphasis_preset(v, &o->emphasis, err);
    if (st) {
        o->emphasis = keep;
        return st;
    }
    o->emphasis.blocks = keep.blocks;
    o->emphasis.ceiling = keep.ceiling;
    o->emphasis.hand_max_mps = keep.hand_max_mps;
    o->emphasis.foot_max_mps = keep.foot_max_mps;
    o->emphasis.limbs = keep.limbs;
    o->emphasis.limb_mask = keep.limb_mask;
    o->emphasis.penetration = keep.penetration;
    o->emphasis.body = keep.body;
    o->emphasis.pen = keep.pen;
    return KIRE_OK;
}

static kire_status set_body(kire_convert_opts *o, const char *v, kire_error *err)
{
    size_t n = strlen(v);
    if (!strcmp(v, "average")) o->emphasis.body.build = KIRE_BODY_AVERAGE;
    else if (!strcmp(v, "slim")) o->emphasis.body.build = KIRE_BODY_SLIM;
    else if (!strcmp(v, "broad")) o->emphasis.body.build = KIRE_BODY_BROAD;
    else if (n > 5 && !strcmp(v + n - 5, ".json")) return kire_collision_opts_load(v, &o->emphasis.body, err);
    else return kire_error_set(err, KIRE_ERR_ARG, "--body must be slim, average, broad or a FILE.json of part radii, not '%s'", v);
    return KIRE_OK;
}

static kire_status set_step(kire_convert_opts *o, const char *v, kire_error *err)
{
    double d;
    if (!number(v, &d) || (d != 1 && d != 2 && d != 3))
        return kire_error_set(err, KIRE_ERR_ARG, "--step must be 1, 2 (on twos) or 3 (on threes), not '%s'", v);
    o->emphasis.step = (int)d;
    return KIRE_OK;
}

static kire_status set_ceiling(kire_convert_opts *o, const char *v, kire_error *err)
{
    double d;
    if (!number(v, &d) || !(d == 0 || (d >= 1 && d <= 10)))
        return kire_error_set(err, KIRE_ERR_ARG, "--ceiling is 0 (off) or 1..10 times the input's peak speed, not '%s'", v);
    o->emphasis.ceiling = d;
    return KIRE_OK;
}

/* ---- settings files ---- */

kire_status kire_convert_opts_load(kire_convert_opts *o, const char *path, kire_error *err)
{
    kire_json *j;
    kire_status st = kire_json_load(path, &j, err);
    if (st) return st;
    if (j->type != KIRE_JSON_OBJECT) {
        kire_json_free(j);
        return kire_error_set(err, KIRE_ERR_FORMAT, "%s: a settings file is one JSON object {\"strength\": 1.5, ...}", path);
    }
    for (size_t i = 0; i < j->n && !st; i++) {
        const kire_json *v = &j->child[i];
        const entry *e = find(v->key);
        char text[64];
        const char *value = text;
        if (!e) st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: unknown setting \"%s\" (kire --help lists them)", path, v->key);
        else if (e->kind == K_STRING)
            st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: \"%s\" names a file; give it on the command line", path, v->key);
        else if (e->kind == K_SWITCH && v->type == KIRE_JSON_BOOL) {
            if (!v->number) continue; /* false: the default */
            value = NULL;
        } else if (v->type == KIRE_JSON_NUMBER) snprintf(text, sizeof text, "%.17g", v->number);
        else if (v->type == KIRE_JSON_STRING) value = v->string;
        else st = kire_error_set(err, KIRE_ERR_FORMAT, "%s: \"%s\" needs %s", path, v->key, e->info.value ? e->info.value : "true or false");
        if (!st) {
            st = kire_convert_opts_set(o, v->key, value, err);
            if (st) kire_error_prefix(err, "%s", path);
        }
    }
    kire_json_free(j);
    return st;
}
