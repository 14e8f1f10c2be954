/*
 * main.c — the `kire` command line. A thin layer: parse options, call the
 * library's stages, show progress on stderr, map errors to one line and an
 * exit code (README, "Exit codes").
 */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <math.h>
#include <strings.h>

#include "kire/bvh.h"
#include "kire/convert.h"
#include "kire/landmarks.h"
#include "kire/render.h"
#include "kire/score.h"
#include "kire/video.h"

#define KIRE_VERSION "0.1.0"

#include "kire/io.h"

/* Set once a command's outputs are in place: a signal after that only stops. */
static volatile sig_atomic_t g_outputs_placed = 0;

/* SIGINT / SIGTERM: at any stage, remove every temporary output and stop
 * (exit 130, README "Exit codes"). Only async-signal-safe calls. */
static void on_signal(int sig)
{
    (void)sig;
    kire_atomic_discard_all();
    static const char msg[] = "\nkire: interrupted; nothing was written\n";
    if (!g_outputs_placed) {
        ssize_t r = write(2, msg, sizeof msg - 1);
        (void)r;
    }
    _exit(130);
}

static void install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

typedef struct progress_state {
    int show;
    double last_draw;
} progress_state;

static int progress_cb(void *user, const kire_progress *p)
{
    progress_state *ps = user;
    if (!ps->show || (p->elapsed - ps->last_draw < 0.1 && p->frame != p->total)) return 0;
    ps->last_draw = p->elapsed;
    double fps = p->elapsed > 0 ? p->frame / p->elapsed : 0;
    char bar[31];
    int filled = p->total > 0 ? (int)(30.0 * p->frame / p->total) : 0;
    if (filled > 30) filled = 30;
    for (int i = 0; i < 30; i++) bar[i] = i < filled ? '#' : '.';
    bar[30] = '\0';
    if (p->total > 0) {
        double left = fps > 0 ? (p->total - p->frame) / fps : 0;
        fprintf(stderr, "\r[%s] %lld/%lld frames  %.1f fps  %.0f s left ", bar, (long long)p->frame,
                (long long)p->total, fps, left > 0 ? left : 0);
    } else {
        fprintf(stderr, "\r%lld frames  %.1f fps ", (long long)p->frame, fps);
    }
    fflush(stderr);
    return 0;
}

static int ends_with(const char *s, const char *suf);
static int same_file(const char *a, const char *b);
static int outputs_collide(const char *input, const char *const *outs, int n);

/* The message on one line, as the terminal should show it: control bytes
 * (and bytes that are not UTF-8) quoted from a bad file become '?'. */
static int fail(const kire_error *e)
{
    char line[sizeof e->msg];
    size_t n = 0;
    const unsigned char *p = (const unsigned char *)e->msg;
    while (*p && n + 1 < sizeof line) {
        int len = *p < 0x80 ? 1 : (*p & 0xE0) == 0xC0 ? 2 : (*p & 0xF0) == 0xE0 ? 3 : (*p & 0xF8) == 0xF0 ? 4 : 0;
        int ok = len > 0 && !(len == 1 && (*p < 0x20 || *p == 0x7F));
        for (int k = 1; ok && k < len; k++) ok = (p[k] & 0xC0) == 0x80;
        if (!ok || n + (size_t)len + 1 > sizeof line) {
            line[n++] = '?';
            p++;
            continue;
        }
        memcpy(line + n, p, (size_t)len);
        n += (size_t)len;
        p += len;
    }
    line[n] = '\0';
    fprintf(stderr, "kire: %s\n", line);
    return kire_status_exit_code(e->code);
}

/* -1 if path ends in one of exts (space-separated, e.g. ".bvh .vmd"), else a usage error. */
static int want_ext(const char *opt, const char *path, const char *exts)
{
    if (!path) return -1;
    size_t n = strlen(path);
    const char *e = exts;
    while (*e) {
        size_t k = strcspn(e, " ");
        if (n > k && !strncasecmp(path + n - k, e, k)) return -1;
        e += k;
        while (*e == ' ') e++;
    }
    char list[64];
    size_t m = 0;
    for (e = exts; *e && m + 5 < sizeof list; e++) {
        if (*e != ' ') list[m++] = *e;
        else m += (size_t)snprintf(list + m, sizeof list - m, " or ");
    }
    list[m] = '\0';
    fprintf(stderr, "kire: %s %s: Kire writes this output as %s; give it a name ending in %s\n", opt, path, list, list);
    return kire_status_exit_code(KIRE_ERR_ARG);
}

static int usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "kire: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, " (see 'kire --help')\n");
    return kire_status_exit_code(KIRE_ERR_ARG);
}

static void print_help(void)
{
    printf("kire %s — video of a person to punchy 3D character motion\n\n"
           "usage:\n"
           "  kire convert INPUT -o OUT.bvh|OUT.vmd [options]  video (or a BVH) to character motion\n"
           "  kire emphasize IN.bvh|IN.vmd -o OUT.bvh|OUT.vmd [--pmx MODEL] [--strength S] [emphasis options]\n"
           "                                               kire emphasis on any BVH or MMD motion\n"
           "  kire blocks INPUT [--pmx MODEL] [--plot OUT.png] [--stats OUT.json]  motion blocks of a BVH, VMD or video\n"
           "  kire resample IN.bvh -o OUT.bvh --fps N      the same motion at another frame rate\n"
           "  kire landmarks INPUT -o OUT.json [options]   3D body landmarks per frame\n"
           "  kire score --truth T.json (--bvh B.bvh | --landmarks L.json)  errors against ground truth (JSON)\n"
           "  kire render-demo -o OUT.mp4 [--truth T.json] [--truth-bvh T.bvh] [--seconds S] [--size WxH]\n"
           "                  [--camera-angle DEG] [--motion IN.bvh [--motion-start S]]\n"
           "                                               render Kire's built-in demo clip\n\n"
           "options:\n"
           "  -o, --output PATH     output file (written atomically; all of a command's outputs or none)\n"
           "  --force               overwrite an existing output file (regular files only)\n"
           "video options (landmarks, convert, blocks):\n"
           "  --model lite|full|heavy  pose model (default full)\n"
           "  --start S, --end S    process only this part of the clip (seconds)\n"
           "  --models DIR          folder with the BlazePose models (default: set-up's folder, or $KIRE_MODEL_DIR)\n"
           "  --threads N           at most N CPU threads for inference (default: the CPUs Kire may use)\n"
           "  --backend auto|xnnpack|reference  inference kernels (default auto)\n"
           "  --timestep MS         feed the smoothing filters a fixed step (MediaPipe test harness: 33.333)\n"
           "  --static              detect on every frame, no tracking or smoothing\n"
           "convert options:\n"
           "  --overlay OUT.mp4     also write the video with the fitted skeleton drawn on it\n"
           "  --landmarks OUT.json  also write the landmarks (as kire landmarks)\n"
           "  --fov DEG             camera field of view across the longer image side (default 60)\n"
           "  --fps N               BVH frame rate (default: the video's)\n"
           "  --per-frame           fit each frame on its own (no whole-clip solve, no contacts)\n"
           "  --trim                output only the frames from the first to the last with a person\n"
           "  --no-contacts         do not plant the feet\n"
           "  --no-upright          keep BlazePose's lean (no average-upright correction)\n"
           "  --smooth LO:HI        smoothing cutoffs (Hz) of a still and of a fast point (default 1:6)\n"
           "  --reproj-weight W     0..1: how far points move onto the image landmarks (default 0.5)\n"
           "  --units cm|m          BVH length unit (default cm)\n"
           "  --format bvh|vmd      output format (default: from the extension; .vmd is MikuMikuDance)\n"
           "  --mmd-scale M         VMD: metres per MMD unit (default: from the model's leg length)\n"
           "  --fk-legs             VMD: legs as FK keys, leg IK turned off (default: 足ＩＫ keys, MMD's IK)\n"
           "  --in-place            keep the hips over the origin (no travel)\n"
           "MikuMikuDance (convert, emphasize, blocks):\n"
           "  --pmx MODEL           the model the VMD is for (.pmx or .pmd; default a standard MMD model)\n"
           "  --keys every|blocks   VMD out (convert, emphasize): a key every frame (default), or keyframes at\n"
           "                        the motion blocks' control points with fitted Bezier curves\n"
           "emphasis (convert, emphasize, blocks):\n"
           "  --emphasis S, --strength S  snap toward each block's start: 0 none, 1 default, up to 3\n"
           "  --preset NAME         none, subtle, default, anime, snappy, cartoon\n"
           "  --hold H              stretch the stops by H of their length (whole body)\n"
           "  --cartoon A           anticipation and follow-through (Cartoon Animation Filter amount)\n"
           "  --step 1|2|3          every frame, on twos, on threes\n"
           "  --spacing F, --still SEC  segmentation: sample spacing (fraction of limb length), still time\n"
           "  --segmentation beats|seed  blocks also at the motion's beats (default), or the paper's rules alone\n"
           "  --ceiling X           a re-timed block's peak speed at most X times the input's (default 2, 0 off)\n"
           "  --max-hand-speed V, --max-foot-speed V  and at most V m/s (default 12 and 16)\n"
           "  --limbs SPEC          joints of unusual skeletons: left_hand=A,B,C;right_foot=D,E,F\n"
           "  --body slim|average|broad|FILE.json  the collision body's build (default average), or part radii in metres\n"
           "  --no-penetration      do not push hands and forearms out of the body, feet onto the floor\n"
           "  --stats OUT.json, --plot OUT.png  (emphasize, blocks) numbers and pictures\n"
           "  -q, --quiet           no progress bar or summary\n"
           "  -h, --help, --version\n",
           KIRE_VERSION);
}

/* kire COMMAND --help: the command's usage line, then the options it takes. */
static void print_command_help(const char *cmd)
{
    static const struct {
        const char *cmd, *usage, *takes;
    } u[] = {
        {"convert", "kire convert INPUT -o OUT.bvh|OUT.vmd [options]",
         "-o, --force, -q, video options, convert options, MikuMikuDance options, emphasis options"},
        {"emphasize", "kire emphasize IN.bvh|IN.vmd -o OUT.bvh|OUT.vmd [--pmx MODEL] [--stats OUT.json] [--plot OUT.png]",
         "-o, --force, -q, emphasis options, --units, --pmx, --keys"},
        {"blocks", "kire blocks INPUT [--pmx MODEL] [--plot OUT.png] [--stats OUT.json]",
         "--force, -q, video options (for a video INPUT), emphasis options, --pmx"},
        {"resample", "kire resample IN.bvh -o OUT.bvh --fps N", "-o, --fps, --force"},
        {"landmarks", "kire landmarks INPUT -o OUT.json [options]", "-o, --force, -q, video options"},
        {"score", "kire score --truth T.json (--bvh B.bvh | --landmarks L.json)", "(prints one JSON object)"},
        {"render-demo",
         "kire render-demo -o OUT.mp4 [--truth T.json] [--truth-bvh T.bvh] [--seconds S] [--size WxH] [--camera-angle DEG] "
         "[--motion IN.bvh [--motion-start S]]",
         "-o, --force"},
    };
    for (size_t i = 0; i < sizeof u / sizeof u[0]; i++)
        if (!strcmp(cmd, u[i].cmd)) {
            printf("usage: %s\ntakes: %s (each explained by kire --help)\n", u[i].usage, u[i].takes);
            return;
        }
    print_help();
}

typedef struct cli_opts {
    const char *cmd;
    const char *stats, *plot;
    const char *input, *output, *models;
    kire_track_opts track;
    kire_convert_opts conv;
    int force, quiet;
} cli_opts;

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(v)) return 0; /* nan and inf are not numbers a user means */
    *out = v;
    return 1;
}

/* Emphasis options shared by convert, emphasize and blocks. Returns 1 if a[i]
 * was one (advancing *i past its value), 0 if not, or an exit code + 100. */
static int parse_emphasis(int argc, char **argv, int *i, kire_emphasis_opts *e, int *on)
{
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    double d;
    static const char *const num_opts[] = {"--strength", "--emphasis", "--hold", "--cartoon", "--step", "--spacing", "--still",
                                           "--ceiling", "--max-hand-speed", "--max-foot-speed", NULL};
    int is_num = 0;
    for (int k = 0; num_opts[k]; k++) is_num |= !strcmp(a, num_opts[k]);
    if (is_num) {
        if (!val) return 100 + usage_error("option %s needs a value", a);
        if (!parse_double(val, &d)) return 100 + usage_error("option needs a number, not '%s'", val);
        (*i)++;
        if (!strcmp(a, "--strength") || !strcmp(a, "--emphasis")) {
            if (d < 0 || d > 3) return 100 + usage_error("--strength must be between 0 and 3, not '%s'", val);
            e->strength = d;
        } else if (!strcmp(a, "--hold")) {
            if (d < 0 || d > 4) return 100 + usage_error("--hold must be between 0 and 4, not '%s'", val);
            e->hold = d;
        } else if (!strcmp(a, "--cartoon")) {
            if (d < 0 || d > 10) return 100 + usage_error("--cartoon must be between 0 and 10, not '%s'", val);
            e->cartoon = d;
        } else if (!strcmp(a, "--step")) {
            if (d != 1 && d != 2 && d != 3) return 100 + usage_error("--step must be 1, 2 (on twos) or 3 (on threes), not '%s'", val);
            e->step = (int)d;
        } else if (!strcmp(a, "--ceiling")) {
            if (!(d == 0 || (d >= 1 && d <= 10)))
                return 100 + usage_error("--ceiling is 0 (off) or 1..10 times the input's peak speed, not '%s'", val);
            e->ceiling = d;
        } else if (!strcmp(a, "--max-hand-speed") || !strcmp(a, "--max-foot-speed")) {
            if (!(d > 0 && d <= 100)) return 100 + usage_error("speed limits are in m/s (0..100), not '%s'", val);
            if (a[6] == 'h') e->hand_max_mps = d;
            else e->foot_max_mps = d;
        } else if (!strcmp(a, "--spacing")) {
            if (d <= 0 || d > 1) return 100 + usage_error("--spacing is a fraction of the limb length (0..1), not '%s'", val);
            e->blocks.spacing = d;
        } else {
            if (d <= 0 || d > 5) return 100 + usage_error("--still needs seconds (0..5), not '%s'", val);
            e->blocks.still_seconds = d;
        }
        *on = 1;
        return 1;
    }
    if (!strcmp(a, "--segmentation")) {
        if (!val) return 100 + usage_error("option %s needs a value", a);
        if (!strcmp(val, "beats")) e->blocks.segmentation = KIRE_SEG_BEATS;
        else if (!strcmp(val, "seed")) e->blocks.segmentation = KIRE_SEG_SEED;
        else return 100 + usage_error("--segmentation must be beats or seed, not '%s'", val);
        (*i)++;
        *on = 1;
        return 1;
    }
    if (!strcmp(a, "--preset")) {
        if (!val) return 100 + usage_error("option %s needs a value", a);
        kire_error err;
        kire_emphasis_opts keep = *e; /* a preset sets strength, holds, cartoon and steps only */
        if (kire_emphasis_preset(val, e, &err)) return 100 + fail(&err);
        e->blocks = keep.blocks;
        e->ceiling = keep.ceiling;
        e->hand_max_mps = keep.hand_max_mps;
        e->foot_max_mps = keep.foot_max_mps;
        e->limbs = keep.limbs;
        e->limb_mask = keep.limb_mask;
        e->penetration = keep.penetration;
        e->body = keep.body;
        e->pen = keep.pen;
        (*i)++;
        *on = 1;
        return 1;
    }
    if (!strcmp(a, "--no-penetration")) {
        e->penetration = 0;
        return 1;
    }
    if (!strcmp(a, "--body")) {
        if (!val) return 100 + usage_error("option %s needs a value", a);
        if (!strcmp(val, "average")) e->body.build = KIRE_BODY_AVERAGE;
        else if (!strcmp(val, "slim")) e->body.build = KIRE_BODY_SLIM;
        else if (!strcmp(val, "broad")) e->body.build = KIRE_BODY_BROAD;
        else if (ends_with(val, ".json")) {
            kire_error err;
            if (kire_collision_opts_load(val, &e->body, &err)) return 100 + fail(&err);
        } else return 100 + usage_error("--body must be slim, average, broad or a FILE.json of part radii, not '%s'", val);
        (*i)++;
        return 1;
    }
    if (!strcmp(a, "--limbs")) {
        if (!val) return 100 + usage_error("option %s needs a value", a);
        e->limbs = val;
        (*i)++;
        return 1;
    }
    return 0;
}

/* Options of the video stages, the same for every command that reads a
 * video (landmarks, convert, blocks). Returns as parse_emphasis. */
static int parse_track(int argc, char **argv, int *i, kire_track_opts *t)
{
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    static const char *const with_value[] = {"--model", "--start", "--end", "--timestep", "--models", "--threads", "--backend", NULL};
    if (!strcmp(a, "--static")) {
        t->pose.static_image_mode = 1;
        return 1;
    }
    int known = 0;
    for (int k = 0; with_value[k]; k++) known |= !strcmp(a, with_value[k]);
    if (!known) return 0;
    if (!val) return 100 + usage_error("option %s needs a value", a);
    (*i)++;
    double d;
    if (!strcmp(a, "--model")) {
        if (!strcmp(val, "lite")) t->pose.model = KIRE_POSE_LITE;
        else if (!strcmp(val, "full")) t->pose.model = KIRE_POSE_FULL;
        else if (!strcmp(val, "heavy")) t->pose.model = KIRE_POSE_HEAVY;
        else return 100 + usage_error("--model must be lite, full or heavy, not '%s'", val);
    } else if (!strcmp(a, "--start") || !strcmp(a, "--end") || !strcmp(a, "--timestep")) {
        if (!parse_double(val, &d) || d < 0 || d > 1e6) return 100 + usage_error("bad time value '%s' (seconds, 0 or more)", val);
        if (!strcmp(a, "--start")) t->start = d;
        else if (!strcmp(a, "--end")) t->end = d;
        else t->fixed_timestep = d / 1000.0;
    } else if (!strcmp(a, "--models")) {
        t->pose.model_dir = val;
    } else if (!strcmp(a, "--threads")) {
        if (!parse_double(val, &d) || d < 1 || d > 256 || d != floor(d)) return 100 + usage_error("--threads needs a whole number 1..256, not '%s'", val);
        t->pose.threads = (int)d;
    } else {
        if (!strcmp(val, "auto")) t->pose.backend = KIRE_NN_AUTO;
        else if (!strcmp(val, "xnnpack")) t->pose.backend = KIRE_NN_XNNPACK;
        else if (!strcmp(val, "reference")) t->pose.backend = KIRE_NN_REFERENCE;
        else return 100 + usage_error("--backend must be auto, xnnpack or reference, not '%s'", val);
    }
    return 1;
}

/* What every command's parser ends with: --force, --quiet, an unknown
 * option, the input. Returns -1 when a was taken, else an exit code. */
static int parse_tail(const char *a, int *force, int *quiet, const char **in)
{
    if (!strcmp(a, "--force") || !strcmp(a, "-f")) *force = 1;
    else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) *quiet = 1;
    else if (a[0] == '-' && a[1]) return usage_error("unknown option %s", a);
    else if (!*in) *in = a;
    else return usage_error("unexpected argument '%s'", a);
    return -1;
}

/* Returns -1 on success, else an exit code. */
static int parse_common(int argc, char **argv, cli_opts *o)
{
    memset(o, 0, sizeof *o);
    o->cmd = argv[1];
    kire_track_opts_default(&o->track);
    kire_convert_opts_default(&o->conv);
    int is_convert = !strcmp(argv[1], "convert"), rc;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_VAL                                                     \
    do {                                                             \
        if (!val) return usage_error("option %s needs a value", a); \
        i++;                                                         \
    } while (0)
        int er = is_convert ? parse_emphasis(argc, argv, &i, &o->conv.emphasis, &o->conv.emphasize) : 0;
        if (!er) er = parse_track(argc, argv, &i, &o->track);
        if (er >= 100) return er - 100;
        if (er == 1) continue;
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            NEED_VAL;
            o->output = val;
        } else if (is_convert && !strcmp(a, "--overlay")) {
            NEED_VAL;
            o->conv.overlay_out = val;
        } else if (is_convert && !strcmp(a, "--landmarks")) {
            NEED_VAL;
            o->conv.landmarks_out = val;
        } else if (is_convert && !strcmp(a, "--fov")) {
            NEED_VAL;
            double d;
            if (!parse_double(val, &d) || d < 10 || d > 170) return usage_error("--fov needs degrees between 10 and 170, not '%s'", val);
            o->conv.fit.fov_deg = d;
        } else if (is_convert && !strcmp(a, "--fps")) {
            NEED_VAL;
            double d;
            if (!parse_double(val, &d) || d < 1 || d > 240) return usage_error("--fps needs 1..240, not '%s'", val);
            o->conv.fit.fps = d;
        } else if (is_convert && !strcmp(a, "--units")) {
            NEED_VAL;
            if (!strcmp(val, "cm")) o->conv.bvh_unit = 0.01;
            else if (!strcmp(val, "m")) o->conv.bvh_unit = 1.0;
            else return usage_error("--units must be cm or m, not '%s'", val);
        } else if (is_convert && !strcmp(a, "--format")) {
            NEED_VAL;
            if (!strcmp(val, "bvh")) o->conv.format = KIRE_FORMAT_BVH;
            else if (!strcmp(val, "vmd")) o->conv.format = KIRE_FORMAT_VMD;
            else return usage_error("--format must be bvh or vmd, not '%s'", val);
        } else if (is_convert && !strcmp(a, "--pmx")) {
            NEED_VAL;
            o->conv.mmd_model = val;
        } else if (is_convert && !strcmp(a, "--mmd-scale")) {
            NEED_VAL;
            double d;
            if (!parse_double(val, &d) || !(d > 0.001 && d < 10)) return usage_error("--mmd-scale needs metres per MMD unit (e.g. 0.08), not '%s'", val);
            o->conv.mmd.scale = d;
        } else if (is_convert && !strcmp(a, "--fk-legs")) {
            o->conv.mmd.fk_legs = 1;
        } else if (is_convert && !strcmp(a, "--keys")) {
            NEED_VAL;
            if (!strcmp(val, "every")) o->conv.vmd_keys = KIRE_VMD_KEYS_EVERY_FRAME;
            else if (!strcmp(val, "blocks")) o->conv.vmd_keys = KIRE_VMD_KEYS_BLOCKS;
            else return usage_error("--keys must be every (a key every frame) or blocks (at the control points), not '%s'", val);
        } else if (is_convert && !strcmp(a, "--in-place")) {
            o->conv.in_place = 1;
        } else if (is_convert && !strcmp(a, "--per-frame")) {
            o->conv.fit.solver = KIRE_FIT_PER_FRAME;
        } else if (is_convert && !strcmp(a, "--trim")) {
            o->conv.fit.trim = 1;
        } else if (is_convert && !strcmp(a, "--no-contacts")) {
            o->conv.fit.contacts = 0;
        } else if (is_convert && !strcmp(a, "--no-upright")) {
            o->conv.fit.upright = 0;
        } else if (is_convert && !strcmp(a, "--reproj-weight")) {
            NEED_VAL;
            double d;
            if (!parse_double(val, &d) || !(d >= 0 && d <= 1)) return usage_error("--reproj-weight needs 0..1, not '%s'", val);
            o->conv.fit.reproj_weight = d;
        } else if (is_convert && !strcmp(a, "--smooth")) {
            NEED_VAL;
            double lo, hi;
            char tail;
            if (sscanf(val, "%lf:%lf%c", &lo, &hi, &tail) != 2 || !(lo > 0 && hi >= lo && hi <= 30))
                return usage_error("--smooth needs LO:HI cutoffs in Hz (0 < LO <= HI <= 30), not '%s'", val);
            o->conv.fit.smooth_min_hz = lo;
            o->conv.fit.smooth_max_hz = hi;
        } else if ((rc = parse_tail(a, &o->force, &o->quiet, &o->input)) >= 0) {
            return rc;
        }
    }
    if (!o->input) return usage_error("%s needs an input file", argv[1]);
    if (!o->output) return usage_error("%s needs an output: -o OUT", argv[1]);
    return -1;
}

typedef struct landmarks_job {
    kire_landmarks_writer writer;
    int opened;
    const char *output, *input;
    const char *model;
    int force;
} landmarks_job;

static kire_status write_frame(void *user, const kire_track_frame *f, kire_error *err)
{
    landmarks_job *job = user;
    if (!job->opened) {
        kire_landmarks_meta meta = {job->input, f->image->width, f->image->height, f->video->fps, job->model};
        kire_status st = kire_landmarks_writer_open(&job->writer, job->output, &meta, job->force, err);
        if (st) return st;
        job->opened = 1;
    }
    return kire_landmarks_writer_frame(&job->writer, f->t, f->result, err);
}

static int cmd_landmarks(int argc, char **argv)
{
    cli_opts o;
    int rc = parse_common(argc, argv, &o);
    if (rc >= 0) return rc;
    kire_error err;
    kire_error_clear(&err);
    /* Refuse early: a bad output path should not cost a whole video's work. */
    const char *outs[1] = {o.output};
    if ((rc = outputs_collide(o.input, outs, 1)) >= 0 || (rc = want_ext("-o", o.output, ".json")) >= 0) return rc;
    if (kire_output_check(o.output, o.force, &err)) return fail(&err);
    landmarks_job job = {.output = o.output, .input = o.input, .model = kire_pose_model_name(o.track.pose.model),
                         .force = o.force};
    progress_state ps = {!o.quiet && isatty(2), -1};
    o.track.progress = progress_cb;
    o.track.progress_user = &ps;
    o.track.on_frame = write_frame;
    o.track.frame_user = &job;
    kire_track_summary sum;
    kire_status st = kire_track_video(o.input, &o.track, NULL, &sum, &err);
    if (ps.show) fputc('\n', stderr);
    if (!st && job.opened) st = kire_landmarks_writer_commit(&job.writer, &err);
    else if (job.opened) kire_landmarks_writer_abort(&job.writer);
    if (st) return fail(&err);
    if (!o.quiet)
        fprintf(stderr, "kire: %lld frames, person found in %lld, %.1f fps -> %s\n", (long long)sum.frames,
                (long long)sum.frames_with_person, sum.seconds > 0 ? sum.frames / sum.seconds : 0.0, o.output);
    return 0;
}

static int cmd_convert(int argc, char **argv)
{
    cli_opts o;
    int rc = parse_common(argc, argv, &o);
    if (rc >= 0) return rc;
    kire_error err;
    kire_error_clear(&err);
    progress_state ps = {!o.quiet && isatty(2), -1};
    o.conv.track = o.track;
    o.conv.track.progress = progress_cb;
    o.conv.track.progress_user = &ps;
    o.conv.overwrite = o.force;
    kire_convert_summary sum;
    const char *outs[3] = {o.output, o.conv.landmarks_out, o.conv.overlay_out};
    if ((rc = outputs_collide(o.input, outs, 3)) >= 0 || (rc = want_ext("--landmarks", o.conv.landmarks_out, ".json")) >= 0)
        return rc;
    int from_bvh = ends_with(o.input, ".bvh");
    if (ends_with(o.input, ".vmd"))
        return usage_error("a VMD is not a video: to change it use kire emphasize %s -o OUT.vmd|OUT.bvh --pmx MODEL", o.input);
    if (from_bvh && same_file(o.input, o.output)) return usage_error("the output %s is the input: write to a new file", o.output);
    kire_status st = from_bvh ? kire_convert_bvh(o.input, o.output, &o.conv, &sum, &err)
                              : kire_convert(o.input, o.output, &o.conv, &sum, &err);
    if (ps.show) fputc('\n', stderr);
    if (st) return fail(&err);
    if (!o.quiet && sum.format == KIRE_FORMAT_VMD)
        fprintf(stderr, "kire: VMD for %s: %d bones x %d frames at 30 fps, %.4f m per MMD unit, legs %s\n",
                o.conv.mmd_model ? o.conv.mmd_model : "the standard MMD model", sum.mmd.n_bones, sum.mmd.n_frames, sum.mmd.scale,
                sum.mmd.leg_ik ? "by leg IK (足ＩＫ keyed)" : "as FK keys, leg IK turned off at frame 0");
    if (!o.quiet && sum.format == KIRE_FORMAT_VMD && o.conv.vmd_keys == KIRE_VMD_KEYS_BLOCKS)
        fprintf(stderr, "kire: keyframes at the motion blocks' control points: %d keys instead of %d, wrists and feet within %.2f cm\n",
                sum.vmd_keys, sum.vmd_every_frame_keys, sum.vmd_key_error_m * 100);
    if (from_bvh) {
        if (!o.quiet) fprintf(stderr, "kire: %d frames at %.3g fps, %.1f s -> %s\n", sum.out_frames, sum.fps, sum.seconds, o.output);
        return 0;
    }
    if (!o.quiet) {
        fprintf(stderr, "kire: %lld frames, person found in %lld (frames %d-%d), %d BVH frames at %.3g fps, "
                        "hips travelled %.2f m, reprojection %.1f px, %.1f s -> %s\n",
                (long long)sum.track.frames, (long long)sum.track.frames_with_person, sum.fit.first_frame,
                sum.fit.last_frame, sum.out_frames, sum.fps, sum.fit.root_travel, sum.reproj_px, sum.seconds, o.output);
        if (o.conv.fit.solver == KIRE_FIT_CLIP)
            fprintf(stderr, "kire: whole-clip solve: %d frames with left/right repaired, %d heel-frames planted (both feet), "
                            "%d missing frames bridged, body turned %.1f° upright%s\n",
                    sum.fit.swaps_repaired, sum.fit.contact_frames, sum.fit.gap_frames, sum.fit.lean_deg,
                    o.conv.fit.trim ? "" : ", poses held before and after the person");
        if (sum.penetration)
            fprintf(stderr, "kire: penetration: %d frames with a limb in the body or the floor (deepest %.1f cm) -> %d (%.1f cm), "
                            "%d frames corrected\n",
                    sum.pen_frames_before, sum.pen_max_before_m * 100, sum.pen_frames_after, sum.pen_max_after_m * 100,
                    sum.pen_frames_changed);
        if (o.conv.overlay_out) fprintf(stderr, "kire: overlay -> %s\n", o.conv.overlay_out);
        if (o.conv.landmarks_out) fprintf(stderr, "kire: landmarks -> %s\n", o.conv.landmarks_out);
    }
    return 0;
}

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && !strcasecmp(s + a - b, suf);
}

/* A line per limb: blocks, time to peak per movement, the path, the fastest frame. */
static void print_limbs(const kire_emphasis_report *rep, const kire_emphasis_metrics *met)
{
    for (int l = 0; l < KIRE_LIMB_COUNT; l++) {
        const kire_limb_metrics *lm = &met->limb[l];
        if (!rep->limb[l].found) {
            fprintf(stderr, "kire: %s: not found (name it with --limbs)\n", kire_limb_names[l]);
            continue;
        }
        char peak[64] = "none (no movement)";
        if (lm->n_movements > 0 && isfinite(lm->movement_peak_in) && isfinite(lm->movement_peak_out))
            snprintf(peak, sizeof peak, "%.2f -> %.2f (%d)", lm->movement_peak_in, lm->movement_peak_out, lm->n_movements);
        fprintf(stderr,
                "kire: %-10s %3d blocks (%d moving, %d eased to the ceiling), per movement time to peak %s, "
                "path within %.2f mm (95 %%, max %.2f), fastest %.1f -> %.1f m/s\n",
                kire_limb_names[l], lm->n_blocks, lm->n_motion_blocks, rep->limb[l].n_limited, peak, lm->p95_path_dev_mm,
                lm->max_path_dev_mm, lm->peak_speed_in, lm->peak_speed_out);
    }
}

/* One line: what the penetration pass found and left. */
static void print_penetration(const kire_emphasis_report *rep)
{
    if (!rep->have_penetration) return;
    const kire_penetration_report *p = &rep->penetration;
    int contacts = 0;
    for (int i = 0; i < p->n_before; i++) contacts += p->before[i].contact;
    fprintf(stderr, "kire: penetration: %d frames with a limb in the body or the floor (deepest %.1f cm) -> %d (%.1f cm), "
                    "%d frames corrected, %d touches left alone\n",
            p->frames_in_before, p->max_depth_before_m * 100, p->frames_in_after, p->max_depth_after_m * 100, p->frames_changed,
            contacts);
}

/* kire emphasize IN.bvh -o OUT.bvh and kire blocks INPUT: options after the command. */
static int cmd_emphasize_or_blocks(int argc, char **argv, int is_blocks)
{
    kire_emphasis_opts e;
    kire_emphasis_opts_default(&e);
    kire_track_opts track;
    kire_track_opts_default(&track);
    kire_fit_opts fit;
    kire_fit_opts_default(&fit);
    const char *in = NULL, *out = NULL, *stats = NULL, *plot = NULL, *pmx = NULL;
    int force = 0, quiet = 0, on = 0, keys_blocks = 0;
    double unit = 0;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        int er = parse_emphasis(argc, argv, &i, &e, &on);
        if (!er) {
            kire_track_opts probe = track;
            int at = i;
            er = parse_track(argc, argv, &i, is_blocks ? &track : &probe);
            if (er == 1 && !is_blocks) {
                fprintf(stderr, "kire: %s is for a video's pose tracking; emphasize reads BVH and VMD motion "
                                "(for a video: kire convert or kire blocks)\n", argv[at]);
                return kire_status_exit_code(KIRE_ERR_ARG);
            }
        }
        if (er >= 100) return er - 100;
        if (er == 1) continue;
        if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && !is_blocks) {
            if (!val) return usage_error("option %s needs a value", a);
            out = argv[++i];
        } else if (!strcmp(a, "--stats") || !strcmp(a, "--plot")) {
            if (!val) return usage_error("option %s needs a value", a);
            if (!strcmp(a, "--stats")) stats = argv[++i];
            else plot = argv[++i];
        } else if (!strcmp(a, "--pmx") && val) {
            pmx = argv[++i];
        } else if (!strcmp(a, "--keys") && val) {
            i++;
            if (!strcmp(val, "every")) keys_blocks = 0;
            else if (!strcmp(val, "blocks")) keys_blocks = 1;
            else return usage_error("--keys must be every (a key every frame) or blocks (at the control points), not '%s'", val);
        } else if (!strcmp(a, "--units") && val && !is_blocks) {
            i++;
            if (!strcmp(val, "cm")) unit = 0.01;
            else if (!strcmp(val, "m")) unit = 1;
            else return usage_error("--units must be cm or m, not '%s'", val);
        } else if ((er = parse_tail(a, &force, &quiet, &in)) >= 0) {
            return er;
        }
    }
    if (!in) return usage_error("%s needs an input file", argv[1]);
    if (!is_blocks && !out) return usage_error("%s needs an output: -o OUT.bvh", argv[1]);
    if (is_blocks && !stats && !plot) return usage_error("%s needs --plot OUT.png and/or --stats OUT.json", argv[1]);
    (void)on;
    kire_error err;
    kire_error_clear(&err);
    if ((out && kire_output_check(out, force, &err)) || (stats && kire_output_check(stats, force, &err)) ||
        (plot && kire_output_check(plot, force, &err)))
        return fail(&err);
    const char *outs[3] = {out, stats, plot};
    int rc_c = outputs_collide(in, outs, 3);
    if (rc_c < 0) rc_c = want_ext("-o", out, ".bvh .vmd");
    if (rc_c < 0) rc_c = want_ext("--stats", stats, ".json");
    if (rc_c < 0) rc_c = want_ext("--plot", plot, ".png");
    if (rc_c >= 0) return rc_c;
    kire_motion m;
    kire_fit_info fi;
    memset(&fi, 0, sizeof fi);
    int from_vmd = ends_with(in, ".vmd"), from_video = !ends_with(in, ".bvh") && !from_vmd;
    kire_status st;
    kire_motion em;
    kire_emphasis_report rep;
    kire_vmd vin, vout;
    memset(&vin, 0, sizeof vin);
    memset(&vout, 0, sizeof vout);
    if (from_vmd) { /* an MMD motion on its model: emphasised through Kire's motion and back */
        kire_mmd_model model;
        st = pmx ? kire_mmd_model_read(pmx, &model, &err) : kire_mmd_model_standard(&model, &err);
        if (st) return fail(&err);
        if (!(st = kire_vmd_read(in, &vin, &err))) st = kire_mmd_emphasize(&model, &vin, &e, &vout, &rep, &em, &err);
        int every = 0;
        double moved = 0;
        if (!st && keys_blocks && !(st = kire_mmd_keyframes(&model, &rep, 0.08, &vout, &every, &moved, &err)) && !quiet)
            fprintf(stderr, "kire: keyframes at the motion blocks' control points: %d keys instead of %d, wrists and feet within %.2f cm\n",
                    vout.n_bone_keys, every, moved * 100);
        if (!st && out && ends_with(out, ".vmd")) st = kire_vmd_write(out, &vout, force, &err);
        else if (!st && out) {
            kire_bvh_write_opts wo = {unit, force};
            st = kire_bvh_write(out, &em, &wo, &err);
        }
        kire_mmd_model_free(&model);
        kire_vmd_free(&vin);
        kire_vmd_free(&vout);
        if (st) return fail(&err);
        out = NULL; /* written */
        memset(&m, 0, sizeof m);
        goto measure;
    }
    if (from_video) {
        if (!is_blocks) return usage_error("emphasize reads a BVH file; for a video use: kire convert %s -o OUT.bvh --emphasis 1", in);
        progress_state ps = {!quiet && isatty(2), -1};
        track.progress = progress_cb;
        track.progress_user = &ps;
        st = kire_motion_from_video(in, &track, &fit, &m, &fi, NULL, &err);
        if (ps.show) fputc('\n', stderr);
    } else {
        st = kire_bvh_read(in, NULL, &m, &err);
    }
    if (st) return fail(&err);
    if ((st = kire_emphasize(&m, &e, &em, &rep, &err))) {
        kire_motion_free(&m);
        return fail(&err);
    }
measure:;
    kire_emphasis_metrics met;
    memset(&met, 0, sizeof met);
    if (em.n_frames == rep.base.n_frames) st = kire_emphasis_measure(&rep, &em, &met, &err);
    if (!st && out) {
        kire_bvh_write_opts wo = {unit, force};
        st = kire_bvh_write(out, &em, &wo, &err);
    }
    if (!st && stats) st = kire_emphasis_write_stats(stats, force, in, &e, &rep, &met, &err);
    if (!st && plot) {
        /* With a video: thumbnails of the frames where the right hand's blocks start. */
        kire_plot_thumb thumbs[10];
        kire_image imgs[10];
        int nt = 0, want[10], nw = 0;
        memset(imgs, 0, sizeof imgs);
        const kire_limb_report *rh = &rep.limb[KIRE_LIMB_RIGHT_HAND];
        for (int k = 0; from_video && rh->found && k < rh->blocks.n_blocks && nw < 10; k++) {
            int f = rh->blocks.cp_frame[rh->blocks.block_first[k]];
            if (nw == 0 || want[nw - 1] != f) want[nw++] = f;
        }
        kire_error terr; /* thumbnails are a nicety: a clip that will not decode again just has none */
        if (nw && kire_video_frames_at(in, fi.start_time, m.frame_time, want, nw, imgs, &nt, &terr)) nt = 0;
        for (int i = 0; i < nt; i++) thumbs[i] = (kire_plot_thumb){want[i], &imgs[i]};
        char title[512];
        snprintf(title, sizeof title, "Kire motion blocks: %.200s  (strength %.2g)", in, e.strength);
        st = kire_plot_blocks(plot, force, title, &rep, &em, thumbs, nt, &err);
        for (int i = 0; i < 10; i++) kire_image_free(&imgs[i]);
    }
    if (!st && !quiet) {
        print_limbs(&rep, &met);
        print_penetration(&rep);
        if (out) fprintf(stderr, "kire: %d frames -> %s\n", em.n_frames, out);
    }
    kire_emphasis_metrics_free(&met);
    kire_emphasis_report_free(&rep);
    kire_motion_free(&em);
    kire_motion_free(&m);
    return st ? fail(&err) : 0;
}

static int cmd_score(int argc, char **argv)
{
    const char *truth = NULL, *bvh = NULL, *lm = NULL;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) continue; /* the figures go to stdout regardless */
        if (i + 1 >= argc) return usage_error("option %s needs a value", a);
        if (!strcmp(a, "--truth")) truth = argv[++i];
        else if (!strcmp(a, "--bvh")) bvh = argv[++i];
        else if (!strcmp(a, "--landmarks")) lm = argv[++i];
        else return usage_error("score: unexpected argument '%s'", a);
    }
    if (!bvh && !lm) return usage_error("%s needs --bvh B.bvh or --landmarks L.json (and --truth T.json)", argv[1]);
    kire_error err;
    kire_track3d gt, pr;
    memset(&gt, 0, sizeof gt);
    if (truth && kire_track3d_from_truth(truth, &gt, &err)) return fail(&err);
    kire_status st = bvh ? kire_track3d_from_bvh(bvh, &pr, &err) : kire_track3d_from_landmarks(lm, &pr, &err);
    if (st) {
        kire_track3d_free(&gt);
        return fail(&err);
    }
    kire_score s;
    /* Without a truth file: the prediction's own smoothness and bone spread (real clips). */
    st = kire_score_tracks(&pr, truth ? &gt : &pr, &s, &err);
    kire_track3d_free(&gt);
    kire_track3d_free(&pr);
    if (st) return fail(&err);
    /* One JSON object on stdout: the figures, mm (per frame, per frame^2, per frame^3). */
    /* A figure that does not apply (no contacts, no truth) is null: JSON has no nan. */
    const char *names[] = {"mpjpe_mm", "pa_mpjpe_mm", "accel_err_mm", "jitter_mm", "jitter_true_mm", "foot_slide_mm",
                           "penetration_mm", "floating_mm", "bone_std_mm", "hand_peak_ratio"};
    const double vals[] = {s.mpjpe_mm, s.pa_mpjpe_mm, s.accel_err_mm, s.jitter_mm, s.jitter_true_mm, s.foot_slide_mm,
                           s.penetration_mm, s.floating_mm, s.bone_std_mm, s.hand_peak_ratio};
    printf("{\"frames\": %d", s.frames);
    for (size_t k = 0; k < sizeof vals / sizeof vals[0]; k++) {
        if (isfinite(vals[k])) printf(", \"%s\": %.3f", names[k], vals[k]);
        else printf(", \"%s\": null", names[k]);
    }
    printf("}\n");
    return 0;
}

static int cmd_render_demo(int argc, char **argv)
{
    kire_demo_clip_opts o;
    kire_demo_clip_opts_default(&o);
    const char *out = NULL;
    int seconds_given = 0;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        double d;
        if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && val) {
            out = argv[++i];
        } else if (!strcmp(a, "--motion") && val) {
            o.motion_bvh = argv[++i];
        } else if (!strcmp(a, "--motion-start") && val) {
            if (!parse_double(argv[++i], &d) || !(d >= 0 && d <= 36000))
                return usage_error("--motion-start needs seconds (0 or more), not '%s'", argv[i]);
            o.motion_start = d;
        } else if (!strcmp(a, "--truth") && val) {
            o.truth_json = argv[++i];
        } else if (!strcmp(a, "--truth-bvh") && val) {
            o.truth_bvh = argv[++i];
        } else if (!strcmp(a, "--camera-angle") && val) {
            if (!parse_double(argv[++i], &d) || d < -90 || d > 90) return usage_error("--camera-angle needs -90..90 degrees, not '%s'", argv[i]);
            o.camera_angle_deg = d;
        } else if (!strcmp(a, "--seconds") && val) {
            if (!parse_double(argv[++i], &d) || !(d > 0 && d <= 600)) return usage_error("--seconds needs 0..600, not '%s'", argv[i]);
            o.seconds = d;
            seconds_given = 1;
        } else if (!strcmp(a, "--size") && val) {
            int w, h;
            if (sscanf(argv[++i], "%dx%d", &w, &h) != 2 || w < 64 || h < 64 || w > 3840 || h > 2160)
                return usage_error("--size needs WxH between 64x64 and 3840x2160, not '%s'", argv[i]);
            o.width = w;
            o.height = h;
        } else if (!strcmp(a, "--force") || !strcmp(a, "-f")) {
            o.overwrite = 1;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            /* it prints nothing but errors anyway */
        } else {
            return usage_error("render-demo: unexpected argument '%s'", a);
        }
    }
    if (!out) return usage_error("%s needs an output: -o OUT.mp4", argv[1]);
    const char *outs[3] = {out, o.truth_json, o.truth_bvh};
    int rc = outputs_collide(o.motion_bvh, outs, 3);
    if (rc < 0) rc = want_ext("--truth", o.truth_json, ".json");
    if (rc < 0) rc = want_ext("--truth-bvh", o.truth_bvh, ".bvh");
    if (rc >= 0) return rc;
    if (o.motion_bvh && !seconds_given) o.seconds = 0; /* the whole motion */
    kire_error err;
    if (kire_render_demo_clip(out, &o, &err)) return fail(&err);
    return 0;
}

/* 1 if the two paths name the same existing file. */
static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* Refuses before any work an output that is the input or another output (by
 * name, or the same existing file). Returns an exit code, or -1 if all differ. */
static int outputs_collide(const char *input, const char *const *outs, int n)
{
    for (int i = 0; i < n; i++) {
        if (!outs[i]) continue;
        if (input && (!strcmp(outs[i], input) || same_file(outs[i], input)))
            return usage_error("the output %s is the input: write to a new file", outs[i]);
        for (int j = i + 1; j < n; j++)
            if (outs[j] && (!strcmp(outs[i], outs[j]) || same_file(outs[i], outs[j])))
                return usage_error("two outputs are the same file %s: give each its own path", outs[i]);
    }
    return -1;
}

/* kire resample IN.bvh -o OUT.bvh --fps N */
static int cmd_resample(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    double fps = 0;
    int force = 0, quiet = 0, rc;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "-o") || !strcmp(a, "--output") || !strcmp(a, "--fps")) {
            if (!val) return usage_error("option %s needs a value", a);
            if (strcmp(a, "--fps")) out = argv[++i];
            else if (!parse_double(argv[++i], &fps) || !(fps >= 1 && fps <= 1000))
                return usage_error("--fps needs a frame rate from 1 to 1000, not '%s'", val);
        } else if ((rc = parse_tail(a, &force, &quiet, &in)) >= 0) {
            return rc; /* -q: it prints nothing but errors anyway */
        }
    }
    if (!in) return usage_error("%s needs an input BVH file", argv[1]);
    if (!out) return usage_error("%s needs an output: -o OUT.bvh", argv[1]);
    if (fps <= 0) return usage_error("%s needs the new frame rate: --fps N (for example --fps 30)", argv[1]);
    if (same_file(in, out) || !strcmp(in, out)) return usage_error("the output %s is the input: write the resampled motion to a new file", out);
    rc = want_ext("-o", out, ".bvh");
    if (rc >= 0) return rc;
    kire_error err;
    kire_error_clear(&err);
    if (kire_output_check(out, force, &err)) return fail(&err);
    kire_motion m, r;
    if (kire_bvh_read(in, NULL, &m, &err)) return fail(&err);
    kire_status st = kire_motion_resample(&m, fps, &r, &err);
    kire_motion_free(&m);
    if (st) return fail(&err);
    kire_bvh_write_opts wo = {0, force};
    st = kire_bvh_write(out, &r, &wo, &err);
    kire_motion_free(&r);
    return st ? fail(&err) : 0;
}

static int run_command(int argc, char **argv)
{
    if (!strcmp(argv[1], "landmarks")) return cmd_landmarks(argc, argv);
    if (!strcmp(argv[1], "convert")) return cmd_convert(argc, argv);
    if (!strcmp(argv[1], "render-demo")) return cmd_render_demo(argc, argv);
    if (!strcmp(argv[1], "emphasize")) return cmd_emphasize_or_blocks(argc, argv, 0);
    if (!strcmp(argv[1], "score")) return cmd_score(argc, argv);
    if (!strcmp(argv[1], "blocks")) return cmd_emphasize_or_blocks(argc, argv, 1);
    if (!strcmp(argv[1], "resample")) return cmd_resample(argc, argv);
    return usage_error("unknown command '%s'", argv[1]);
}

int main(int argc, char **argv)
{
    install_signals();
    if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        print_help();
        return argc < 2 ? 2 : 0;
    }
    for (int i = 2; i < argc; i++)
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) { /* kire COMMAND --help */
            print_command_help(argv[1]);
            return 0;
        }
    if (!strcmp(argv[1], "--version")) {
        printf("kire %s\n", KIRE_VERSION);
        return 0;
    }
    /* Every output of a command is placed together at its end, or none is. */
    kire_output_batch_begin();
    int rc = run_command(argc, argv);
    kire_error err;
    if (rc == 0 && kire_output_batch_commit(&err)) return fail(&err);
    if (rc != 0) kire_output_batch_abort();
    g_outputs_placed = 1;
    return rc;
}
