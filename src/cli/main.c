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

#include "kire.h"
#ifdef KIRE_HAVE_STUDIO
#include "../studio/studio.h" /* the program's own part, over kire.h too */
#endif




/* Set once a command's outputs are in place: a signal after that only stops. */
static volatile sig_atomic_t g_outputs_placed = 0;
/* kire batch: the clips finished before a signal stay. */
static volatile sig_atomic_t g_batch_mode = 0;

/* SIGINT / SIGTERM: at any stage, remove every temporary output and stop
 * (exit 130, README "Exit codes"). Only async-signal-safe calls. */
static void on_signal(int sig)
{
    (void)sig;
    kire_atomic_discard_all();
    static const char msg[] = "\nkire: interrupted; nothing was written\n";
    static const char msg_batch[] = "\nkire: interrupted; the clip under way was not written (rerun to finish the list)\n";
    if (g_batch_mode) {
        ssize_t r = write(2, msg_batch, sizeof msg_batch - 1);
        (void)r;
    } else if (!g_outputs_placed) {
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
    const char *stage;  /* the stage last drawn: a new one starts its own clock */
} progress_state;

static int progress_cb(void *user, const kire_progress *p)
{
    progress_state *ps = user;
    if (!ps->stage || strcmp(ps->stage, p->stage)) {
        if (ps->show && ps->stage) fputc('\n', stderr);
        ps->stage = p->stage, ps->last_draw = -1;
    }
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
        fprintf(stderr, "\r%s%s[%s] %lld/%lld frames  %.1f fps  %.0f s left ", strcmp(p->stage, "tracking") ? p->stage : "",
                strcmp(p->stage, "tracking") ? " " : "", bar, (long long)p->frame,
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
           "  kire batch LIST|- -o DIR [options]           every clip of LIST to DIR/NAME.bvh, a JSON line each (resumable)\n"
           "  kire studio [--port N] [--no-browser]        Kire Studio: a local page to convert, tune and download\n"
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
           "  --settings FILE.json  (convert, batch, emphasize, blocks) settings saved by Kire Studio\n"
           "  --overlay OUT.mp4     also write the video with the fitted skeleton drawn on it\n"
           "  --landmarks OUT.json  also write the landmarks (as kire landmarks)\n"
           "  --fov DEG             camera field of view across the longer image side (default 60)\n"
           "  --fps N               BVH frame rate (default: the video's)\n"
           "  --per-frame           fit each frame on its own (no whole-clip solve, no contacts)\n"
           "  --trim                output only the frames from the first to the last with a person\n"
           "  --no-contacts         do not plant the feet\n"
           "  --no-upright          keep BlazePose's lean (no average-upright correction)\n"
           "  --smooth LO:HI        smoothing cutoffs (Hz) of a still and of a moving point (default 1:5)\n"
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
           kire_version());
}

static int parse_double(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(v)) return 0; /* nan and inf are not numbers a user means */
    *out = v;
    return 1;
}

/* ---- one table-driven parser for every command ----
 * Pipeline settings come from the library's table (kire_convert_opts_set:
 * the same words a binding or a settings file uses); the CLI's own options
 * (outputs, inputs of score and render-demo) from cli_table below. */

enum {
    C_LANDMARKS = 1 << 0, C_CONVERT = 1 << 1, C_BATCH = 1 << 2, C_BLOCKS = 1 << 3, C_EMPHASIZE = 1 << 4,
    C_SCORE = 1 << 5, C_RENDER = 1 << 6, C_RESAMPLE = 1 << 7, C_STUDIO = 1 << 8, C_ALL = 0x1ff
};

static const struct {
    const char *name;
    unsigned bit;
} commands[] = {{"landmarks", C_LANDMARKS}, {"convert", C_CONVERT}, {"batch", C_BATCH}, {"blocks", C_BLOCKS},
                {"emphasize", C_EMPHASIZE}, {"score", C_SCORE}, {"render-demo", C_RENDER}, {"resample", C_RESAMPLE},
                {"studio", C_STUDIO}};

static unsigned command_bit(const char *cmd)
{
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(commands[i].name, cmd)) return commands[i].bit;
    return 0;
}

typedef struct cli_opts {
    const char *cmd;
    unsigned bit;                  /* C_* of cmd */
    const char *input, *output;
    const char *stats, *plot;      /* emphasize, blocks */
    const char *truth, *bvh_in, *landmarks_in; /* score */
    kire_demo_clip_opts demo;      /* render-demo */
    int seconds_given;
    double resample_fps;           /* resample */
    kire_convert_opts conv;        /* every pipeline setting */
    const char *host;              /* studio */
    int port, no_browser;
    double max_upload_mb;
    int force, quiet;
} cli_opts;

typedef enum cli_id {
    O_OUTPUT, O_FORCE, O_QUIET, O_STATS, O_PLOT, O_TRUTH, O_BVH, O_LM_IN, O_MOTION, O_MOTION_START, O_TRUTH_BVH,
    O_CAMERA_ANGLE, O_SECONDS, O_SIZE, O_RESAMPLE_FPS, O_SETTINGS, O_PORT, O_HOST, O_NO_BROWSER, O_MAX_UPLOAD
} cli_id;

static const struct cli_opt {
    const char *name, *alias, *value; /* value NULL: a switch */
    unsigned cmds;
    cli_id id;
    const char *help;
} cli_table[] = {
    {"--output", "-o", "PATH", C_ALL & ~(C_BLOCKS | C_SCORE | C_STUDIO), O_OUTPUT, "output file (batch: an existing folder)"},
    {"--force", "-f", NULL, C_ALL & ~(C_SCORE | C_STUDIO), O_FORCE, "overwrite an existing output (regular files only)"},
    {"--quiet", "-q", NULL, C_ALL, O_QUIET, "no progress bar or summary"},
    {"--stats", NULL, "OUT.json", C_EMPHASIZE | C_BLOCKS, O_STATS, "the blocks and timing as numbers"},
    {"--plot", NULL, "OUT.png", C_EMPHASIZE | C_BLOCKS, O_PLOT, "the blocks and timing as a picture"},
    {"--truth", NULL, "T.json", C_SCORE | C_RENDER, O_TRUTH, "score: the truth; render-demo: write it"},
    {"--bvh", NULL, "B.bvh", C_SCORE, O_BVH, "the motion to score"},
    {"--landmarks", NULL, "L.json", C_SCORE, O_LM_IN, "the landmarks to score"},
    {"--motion", NULL, "IN.bvh", C_RENDER, O_MOTION, "play this BVH instead of the demo motion"},
    {"--motion-start", NULL, "S", C_RENDER, O_MOTION_START, "seconds into --motion to start from"},
    {"--truth-bvh", NULL, "T.bvh", C_RENDER, O_TRUTH_BVH, "write the true motion as BVH"},
    {"--camera-angle", NULL, "DEG", C_RENDER, O_CAMERA_ANGLE, "camera turned this far around the figure"},
    {"--seconds", NULL, "S", C_RENDER, O_SECONDS, "length of the clip"},
    {"--size", NULL, "WxH", C_RENDER, O_SIZE, "frame size"},
    {"--fps", NULL, "N", C_RESAMPLE, O_RESAMPLE_FPS, "the new frame rate"},
    {"--port", NULL, "N", C_STUDIO, O_PORT, "listen on this port (default 8421, or a free one when it is taken)"},
    {"--host", NULL, "ADDR", C_STUDIO, O_HOST, "listen on this address (default 127.0.0.1: this computer only)"},
    {"--no-browser", NULL, NULL, C_STUDIO, O_NO_BROWSER, "do not open the page in the browser"},
    {"--max-upload", NULL, "MB", C_STUDIO, O_MAX_UPLOAD, "largest video the page takes (default 2048 MB)"},
    {"--settings", NULL, "FILE.json", C_CONVERT | C_BATCH | C_EMPHASIZE | C_BLOCKS, O_SETTINGS,
     "settings saved by Kire Studio (options after it override it)"},
};

/* Which commands take a library setting: by its group, with a few exceptions. */
static unsigned setting_cmds(const kire_convert_option *s)
{
    if (!strcmp(s->name, "units")) return C_CONVERT | C_BATCH | C_EMPHASIZE;
    if (!strcmp(s->name, "pmx")) return C_CONVERT | C_BATCH | C_EMPHASIZE | C_BLOCKS;
    if (!strcmp(s->name, "keys")) return C_CONVERT | C_BATCH | C_EMPHASIZE;
    switch (s->group) {
    case KIRE_OPTS_TRACK: return C_LANDMARKS | C_CONVERT | C_BATCH | C_BLOCKS;
    case KIRE_OPTS_OUTPUT: return C_CONVERT;
    case KIRE_OPTS_EMPHASIS: return C_CONVERT | C_BATCH | C_EMPHASIZE | C_BLOCKS;
    default: return C_CONVERT | C_BATCH;
    }
}

static const struct cli_opt *cli_find(const char *a, unsigned bit)
{
    for (size_t i = 0; i < sizeof cli_table / sizeof cli_table[0]; i++)
        if ((cli_table[i].cmds & bit) && (!strcmp(a, cli_table[i].name) || (cli_table[i].alias && !strcmp(a, cli_table[i].alias))))
            return &cli_table[i];
    return NULL;
}

/* A number for a CLI option, or -1 after a usage error. */
static int cli_number(const char *val, double lo, double hi, const char *msg, double *out)
{
    if (parse_double(val, out) && *out >= lo && *out <= hi) return 1;
    usage_error(msg, val);
    return -1;
}

/* Sets a CLI option. Returns -1 when taken, else an exit code. */
static int cli_set(cli_opts *o, cli_id id, const char *val)
{
    double d;
    int w, h;
    switch (id) {
    case O_OUTPUT: o->output = val; break;
    case O_FORCE: o->force = o->demo.overwrite = 1; break;
    case O_QUIET: o->quiet = 1; break;
    case O_STATS: o->stats = val; break;
    case O_PLOT: o->plot = val; break;
    case O_TRUTH: o->truth = o->demo.truth_json = val; break;
    case O_BVH: o->bvh_in = val; break;
    case O_LM_IN: o->landmarks_in = val; break;
    case O_MOTION: o->demo.motion_bvh = val; break;
    case O_TRUTH_BVH: o->demo.truth_bvh = val; break;
    case O_MOTION_START:
        if (cli_number(val, 0, 36000, "--motion-start needs seconds (0 or more), not '%s'", &d) < 0) return 2;
        o->demo.motion_start = d;
        break;
    case O_CAMERA_ANGLE:
        if (cli_number(val, -90, 90, "--camera-angle needs -90..90 degrees, not '%s'", &d) < 0) return 2;
        o->demo.camera_angle_deg = d;
        break;
    case O_SECONDS:
        if (cli_number(val, 1e-9, 600, "--seconds needs 0..600, not '%s'", &d) < 0) return 2;
        o->demo.seconds = d;
        o->seconds_given = 1;
        break;
    case O_SIZE:
        if (sscanf(val, "%dx%d", &w, &h) != 2 || w < 64 || h < 64 || w > 3840 || h > 2160)
            return usage_error("--size needs WxH between 64x64 and 3840x2160, not '%s'", val);
        o->demo.width = w;
        o->demo.height = h;
        break;
    case O_PORT:
        if (cli_number(val, 1, 65535, "--port needs 1..65535, not '%s'", &d) < 0) return 2;
        o->port = (int)d;
        break;
    case O_HOST: o->host = val; break;
    case O_NO_BROWSER: o->no_browser = 1; break;
    case O_MAX_UPLOAD:
        if (cli_number(val, 1, 1e6, "--max-upload needs megabytes (1 or more), not '%s'", &d) < 0) return 2;
        o->max_upload_mb = d;
        break;
    case O_SETTINGS: {
        kire_error err;
        if (kire_convert_opts_load(&o->conv, val, &err)) return fail(&err);
        break;
    }
    case O_RESAMPLE_FPS:
        if (cli_number(val, 1, 1000, "--fps needs a frame rate from 1 to 1000, not '%s'", &d) < 0) return 2;
        o->resample_fps = d;
        break;
    }
    return -1;
}

/* A library setting the command does not take: say what it is for. */
static int not_for_command(const cli_opts *o, const char *a, const kire_convert_option *s)
{
    if (o->bit == C_EMPHASIZE && s->group == KIRE_OPTS_TRACK) {
        fprintf(stderr, "kire: %s is for a video's pose tracking; emphasize reads BVH and VMD motion "
                        "(for a video: kire convert or kire blocks)\n", a);
        return kire_status_exit_code(KIRE_ERR_ARG);
    }
    fprintf(stderr, "kire: %s is not an option of kire %s (see 'kire %s --help')\n", a, o->cmd, o->cmd);
    return kire_status_exit_code(KIRE_ERR_ARG);
}

/* One option at argv[*i] (its value after it). Returns -1 when taken, else an exit code. */
static int parse_option(int argc, char **argv, int *i, cli_opts *o)
{
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    const struct cli_opt *c = cli_find(a, o->bit);
    const kire_convert_option *s = c || strncmp(a, "--", 2) ? NULL : kire_convert_option_find(a + 2);
    const char *need = c ? c->value : s ? s->value : NULL;
    if (!c && !s) return usage_error("unknown option %s", a);
    if (s && !(setting_cmds(s) & o->bit)) return not_for_command(o, a, s);
    if (need && !val) return usage_error("option %s needs a value", a);
    if (need) (*i)++;
    if (c) return cli_set(o, c->id, need ? val : NULL);
    kire_error err;
    if (kire_convert_opts_set(&o->conv, s->name, need ? val : NULL, &err))
        return err.code == KIRE_ERR_ARG ? usage_error("%s", err.msg) : fail(&err);
    return -1;
}

/* Parses argv[2..] for command argv[1]. Returns -1 on success, else an exit code. */
static int parse_args(int argc, char **argv, cli_opts *o)
{
    memset(o, 0, sizeof *o);
    o->cmd = argv[1];
    o->bit = command_bit(argv[1]);
    kire_convert_opts_default(&o->conv);
    if (o->bit == C_EMPHASIZE) o->conv.bvh_unit = 0; /* emphasize writes a BVH in its own units unless told (a VMD: cm) */
    /* landmarks writes MediaPipe's own estimate unless told (--second-look): one look a frame. */
    if (o->bit == C_LANDMARKS) o->conv.track.pose.second_look = KIRE_POSE_LOOK_ONCE;
    kire_demo_clip_opts_default(&o->demo);
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        int rc;
        if (a[0] == '-' && a[1]) {
            if ((rc = parse_option(argc, argv, &i, o)) >= 0) return rc;
        } else if (!o->input && !(o->bit & (C_SCORE | C_RENDER | C_STUDIO))) {
            o->input = a;
        } else {
            return usage_error("unexpected argument '%s'", a);
        }
    }
    return -1;
}

/* kire COMMAND --help: the command's usage line, then the options it takes. */
static void print_command_help(const char *cmd)
{
    static const struct {
        const char *cmd, *usage, *takes;
    } u[] = {
        {"convert", "kire convert INPUT -o OUT.bvh|OUT.vmd [options]", "video (or a BVH) to character motion"},
        {"batch", "kire batch LIST|- -o DIR [options]", "every clip of LIST (a path a line) to DIR/NAME.bvh, one JSON line each"},
        {"emphasize", "kire emphasize IN.bvh|IN.vmd -o OUT.bvh|OUT.vmd [--pmx MODEL] [--stats OUT.json] [--plot OUT.png]",
         "kire emphasis on any BVH or MMD motion"},
        {"blocks", "kire blocks INPUT [--pmx MODEL] [--plot OUT.png] [--stats OUT.json]", "motion blocks of a BVH, VMD or video"},
        {"resample", "kire resample IN.bvh -o OUT.bvh --fps N", "the same motion at another frame rate"},
        {"landmarks", "kire landmarks INPUT -o OUT.json [options]", "3D body landmarks per frame"},
        {"studio", "kire studio [--port N] [--host ADDR] [--no-browser]", "Kire Studio: a local page to convert, tune and download"},
        {"score", "kire score --truth T.json (--bvh B.bvh | --landmarks L.json)", "errors against ground truth (one JSON object)"},
        {"render-demo",
         "kire render-demo -o OUT.mp4 [--truth T.json] [--truth-bvh T.bvh] [--seconds S] [--size WxH] [--camera-angle DEG] "
         "[--motion IN.bvh [--motion-start S]]",
         "render Kire's built-in demo clip"},
    };
    unsigned bit = command_bit(cmd);
    for (size_t i = 0; i < sizeof u / sizeof u[0]; i++) {
        if (strcmp(cmd, u[i].cmd)) continue;
        printf("usage: %s\n  %s\noptions:\n", u[i].usage, u[i].takes);
        for (size_t k = 0; k < sizeof cli_table / sizeof cli_table[0]; k++)
            if (cli_table[k].cmds & bit) {
                char left[96];
                snprintf(left, sizeof left, "%s%s%s %s", cli_table[k].alias ? cli_table[k].alias : "",
                         cli_table[k].alias ? ", " : "", cli_table[k].name, cli_table[k].value ? cli_table[k].value : "");
                printf("  %-34s %s\n", left, cli_table[k].help);
            }
        const kire_convert_option *s;
        for (int k = 0; (s = kire_convert_option_at(k)); k++)
            if (setting_cmds(s) & bit) {
                char left[96];
                snprintf(left, sizeof left, "--%s %s", s->name, s->value ? s->value : "");
                printf("  %-34s %s\n", left, s->help);
            }
        return;
    }
    print_help();
}

/* "needs an input" / "needs an output" checks most commands share. */
static int need_io(const cli_opts *o, int need_output)
{
    if (!o->input) return usage_error("%s needs an input file", o->cmd);
    if (need_output && !o->output) return usage_error("%s needs an output: -o OUT", o->cmd);
    return -1;
}

/* The silhouette estimator's line: in how many frames each point was seen. */
static void print_silhouette(const kire_track_opts *t, const kire_track_summary *s)
{
    if (t->estimator != KIRE_ESTIMATOR_SILHOUETTE) return;
    fprintf(stderr, "kire: silhouette (%s): seen in", t->silhouette == KIRE_SILHOUETTE_BACKGROUND ? "background subtracted" : "BlazePose's mask");
    for (int k = 0; k < KIRE_SIL_POINTS; k++)
        fprintf(stderr, "%s %s %lld", k ? "," : "", kire_silhouette_point_names[k], (long long)s->points_found[k]);
    fprintf(stderr, " of %lld frames with a person\n", (long long)s->frames_with_person);
}

static int cmd_landmarks(int argc, char **argv)
{
    cli_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0 || (rc = need_io(&o, 1)) >= 0) return rc;
    kire_error err;
    kire_error_clear(&err);
    /* Refuse early: a bad output path should not cost a whole video's work. */
    const char *outs[1] = {o.output};
    if ((rc = outputs_collide(o.input, outs, 1)) >= 0 || (rc = want_ext("-o", o.output, ".json")) >= 0) return rc;
    if (kire_output_check(o.output, o.force, &err)) return fail(&err);
    progress_state ps = {!o.quiet && isatty(2), -1, NULL};
    kire_track_opts track = o.conv.track;
    track.progress = progress_cb;
    track.progress_user = &ps;
    track.landmarks_out = o.output;
    track.overwrite = o.force;
    kire_track_summary sum;
    kire_status st = kire_track_video(o.input, &track, NULL, &sum, &err);
    if (ps.show) fputc('\n', stderr);
    if (st) return fail(&err);
    if (!o.quiet && sum.backend_note[0]) fprintf(stderr, "kire: ran on the reference kernels (XNNPACK: %s)\n", sum.backend_note);
    if (!o.quiet)
        fprintf(stderr, "kire: %lld frames, person found in %lld, %.1f fps -> %s\n", (long long)sum.frames,
                (long long)sum.frames_with_person, sum.seconds > 0 ? sum.frames / sum.seconds : 0.0, o.output);
    if (!o.quiet) print_silhouette(&track, &sum);
    return 0;
}

static int cmd_convert(int argc, char **argv)
{
    cli_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0 || (rc = need_io(&o, 1)) >= 0) return rc;
    kire_error err;
    kire_error_clear(&err);
    progress_state ps = {!o.quiet && isatty(2), -1, NULL};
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
    if (!o.quiet && sum.track.backend_note[0])
        fprintf(stderr, "kire: ran on the reference kernels (XNNPACK: %s)\n", sum.track.backend_note);
    if (!o.quiet) {
        fprintf(stderr, "kire: %lld frames, person found in %lld (frames %d-%d), %d BVH frames at %.3g fps, "
                        "hips travelled %.2f m, reprojection %.1f px, %.1f s -> %s\n",
                (long long)sum.track.frames, (long long)sum.track.frames_with_person, sum.fit.first_frame,
                sum.fit.last_frame, sum.out_frames, sum.fps, sum.fit.root_travel, sum.reproj_px, sum.seconds, o.output);
        char held[128] = "", cuts[400] = ""; /* only when a gap was too long to bridge, or the person jumped */
        if (sum.fit.held_frames)
            snprintf(held, sizeof held, ", %d held (a gap longer than %g s%s)", sum.fit.held_frames, o.conv.fit.max_gap,
                     sum.fit.cuts ? ", or before a cut" : "");
        if (sum.fit.cuts) {
            char at[160] = "";
            for (int k = 0, len = 0; k < sum.fit.cuts && k < KIRE_FIT_CUTS_LISTED && len < (int)sizeof at - 16; k++)
                len += snprintf(at + len, sizeof at - len, "%s%.2f", k ? ", " : "", sum.fit.cut_time[k]);
            snprintf(cuts, sizeof cuts, ", %d cut%s where the person jumped across the picture (a cut in the video, or "
                     "someone else tracked) at %s%s s: nothing smoothed across, each shot on its own floor, going on from "
                     "where and as the last left off", sum.fit.cuts, sum.fit.cuts > 1 ? "s" : "", at,
                     sum.fit.cuts > KIRE_FIT_CUTS_LISTED ? ", …" : "");
        }
        char roll[48] = ""; /* only when the camera is rolled */
        double roll_deg = asin(fmax(-1, fmin(1, sum.fit.camera.R[0][1]))) * 180 / M_PI;
        if (fabs(roll_deg) >= 0.5) snprintf(roll, sizeof roll, ", roll %.1f°", roll_deg);
        if (o.conv.fit.solver == KIRE_FIT_CLIP)
            fprintf(stderr, "kire: whole-clip solve: %d frames with left/right repaired, %d heel-frames planted (both feet), "
                            "%d missing frames bridged%s%s, turned %.1f° upright (camera pitch %.1f°%s, %s)%s\n",
                    sum.fit.swaps_repaired, sum.fit.contact_frames, sum.fit.gap_frames - sum.fit.held_frames, held, cuts, sum.fit.lean_deg,
                    asin(fmax(-1, fmin(1, sum.fit.camera.R[2][1]))) * 180 / M_PI, roll,
                    sum.fit.floor_level_deg > 0 ? "from the floor under the feet"
                                                : "the whole turn: no travel to tell it from BlazePose's lean",
                    o.conv.fit.trim ? "" : ", poses held before and after the person");
        if (sum.penetration)
            fprintf(stderr, "kire: penetration: %d frames with a limb in the body or the floor (deepest %.1f cm) -> %d (%.1f cm), "
                            "%d frames corrected\n",
                    sum.pen_frames_before, sum.pen_max_before_m * 100, sum.pen_frames_after, sum.pen_max_after_m * 100,
                    sum.pen_frames_changed);
        print_silhouette(&o.conv.track, &sum.track);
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
/* emphasize and blocks: the motion in, emphasised, and what is written of it. */
typedef struct emph_job {
    const cli_opts *o;
    int is_blocks, from_video;
    kire_motion in, out;          /* the input (BVH or video; empty for a VMD) and its emphasis */
    kire_fit_info fit;            /* a video's camera and timeline (thumbnails) */
    kire_emphasis_report rep;
    int have_rep;
    kire_silhouette_track sil;    /* the silhouette estimator's features, drawn on the plot's thumbnails */
    kire_track_summary track;
} emph_job;

/* Every output checked before any work: exists, collides, extension. */
static int emph_check_outputs(const cli_opts *o)
{
    kire_error err;
    if ((o->output && kire_output_check(o->output, o->force, &err)) || (o->stats && kire_output_check(o->stats, o->force, &err)) ||
        (o->plot && kire_output_check(o->plot, o->force, &err)))
        return fail(&err);
    const char *outs[3] = {o->output, o->stats, o->plot};
    int rc = outputs_collide(o->input, outs, 3);
    if (rc < 0) rc = want_ext("-o", o->output, ".bvh .vmd");
    if (rc < 0) rc = want_ext("--stats", o->stats, ".json");
    if (rc < 0) rc = want_ext("--plot", o->plot, ".png");
    return rc;
}

/* An MMD motion on its model: emphasised through Kire's motion and back, written as VMD or BVH. */
static kire_status emph_vmd(emph_job *j, kire_error *err)
{
    const cli_opts *o = j->o;
    kire_mmd_model model;
    kire_vmd vin, vout;
    memset(&vin, 0, sizeof vin);
    memset(&vout, 0, sizeof vout);
    kire_status st = o->conv.mmd_model ? kire_mmd_model_read(o->conv.mmd_model, &model, err) : kire_mmd_model_standard(&model, err);
    if (st) return st;
    if (!(st = kire_vmd_read(o->input, &vin, err)))
        st = kire_mmd_emphasize(&model, &vin, &o->conv.emphasis, &vout, &j->rep, &j->out, err);
    j->have_rep = !st;
    int every = 0;
    double moved = 0;
    if (!st && o->conv.vmd_keys == KIRE_VMD_KEYS_BLOCKS && !(st = kire_mmd_keyframes(&model, &j->rep, 0.08, &vout, &every, &moved, err)) &&
        !o->quiet)
        fprintf(stderr, "kire: keyframes at the motion blocks' control points: %d keys instead of %d, wrists and feet within %.2f cm\n",
                vout.n_bone_keys, every, moved * 100);
    if (!st && o->output && ends_with(o->output, ".vmd")) st = kire_vmd_write(o->output, &vout, o->force, err);
    else if (!st && o->output) { /* a BVH has no IK: the legs posed as MMD poses them; in cm unless told */
        kire_bvh_write_opts wo = {o->conv.bvh_unit > 0 ? o->conv.bvh_unit : 0.01, o->force};
        kire_motion baked;
        memset(&baked, 0, sizeof baked);
        if (!(st = kire_motion_copy(&baked, &j->out, err)) && !(st = kire_mmd_bake(&model, &vin, &baked, err)))
            st = kire_bvh_write(o->output, &baked, &wo, err);
        kire_motion_free(&baked);
    }
    kire_mmd_model_free(&model);
    kire_vmd_free(&vin);
    kire_vmd_free(&vout);
    return st;
}

/* A BVH, or (blocks) a video tracked and fitted, emphasised. */
static kire_status emph_motion(emph_job *j, kire_error *err)
{
    const cli_opts *o = j->o;
    kire_status st;
    if (j->from_video) {
        progress_state ps = {!o->quiet && isatty(2), -1, NULL};
        kire_track_opts track = o->conv.track;
        track.progress = progress_cb;
        track.progress_user = &ps;
        if (o->plot && track.estimator == KIRE_ESTIMATOR_SILHOUETTE) track.silhouette_out = &j->sil;
        st = kire_motion_from_video(o->input, &track, &o->conv.fit, &j->in, &j->fit, &j->track, err);
        if (ps.show) fputc('\n', stderr);
    } else {
        st = kire_bvh_read(o->input, NULL, &j->in, err);
    }
    if (!st) st = kire_emphasize(&j->in, &o->conv.emphasis, &j->out, &j->rep, err);
    j->have_rep = !st;
    if (!st && o->output) {
        kire_bvh_write_opts wo = {o->conv.bvh_unit, o->force};
        st = kire_bvh_write(o->output, &j->out, &wo, err);
    }
    return st;
}

/* The blocks picture; with a video, thumbnails of the frames where the right hand's blocks start. */
static kire_status emph_plot(const emph_job *j, kire_error *err)
{
    kire_plot_thumb thumbs[10];
    kire_image imgs[10];
    int nt = 0, want[10], nw = 0;
    memset(imgs, 0, sizeof imgs);
    const kire_limb_report *rh = &j->rep.limb[KIRE_LIMB_RIGHT_HAND];
    for (int k = 0; j->from_video && rh->found && k < rh->blocks.n_blocks && nw < 10; k++) {
        int f = rh->blocks.cp_frame[rh->blocks.block_first[k]];
        if (nw == 0 || want[nw - 1] != f) want[nw++] = f;
    }
    kire_error terr; /* thumbnails are a nicety: a clip that will not decode again just has none */
    if (nw && kire_video_frames_at(j->o->input, j->fit.start_time, j->in.frame_time, want, nw, imgs, &nt, &terr)) nt = 0;
    for (int i = 0; i < nt; i++) {
        /* Thick enough to show on a thumbnail about 160 px wide. */
        kire_draw_silhouette(&imgs[i], kire_silhouette_track_at(&j->sil, j->fit.start_time + want[i] * j->in.frame_time),
                             (float)(imgs[i].width / 160.0 * 480.0 / (imgs[i].height > 0 ? imgs[i].height : 480)));
        thumbs[i] = (kire_plot_thumb){want[i], &imgs[i]};
    }
    char title[512];
    snprintf(title, sizeof title, "Kire motion blocks: %.200s  (strength %.2g)", j->o->input, j->o->conv.emphasis.strength);
    kire_status st = kire_plot_blocks(j->o->plot, j->o->force, title, &j->rep, &j->out, thumbs, nt, err);
    for (int i = 0; i < 10; i++) kire_image_free(&imgs[i]);
    return st;
}

static int cmd_emphasize_or_blocks(int argc, char **argv, int is_blocks)
{
    cli_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0 || (rc = need_io(&o, !is_blocks)) >= 0) return rc;
    if (is_blocks && !o.stats && !o.plot) return usage_error("%s needs --plot OUT.png and/or --stats OUT.json", argv[1]);
    if ((rc = emph_check_outputs(&o)) >= 0) return rc;
    emph_job j;
    memset(&j, 0, sizeof j);
    j.o = &o;
    j.is_blocks = is_blocks;
    int from_vmd = ends_with(o.input, ".vmd");
    j.from_video = !ends_with(o.input, ".bvh") && !from_vmd;
    if (j.from_video && !is_blocks)
        return usage_error("emphasize reads a BVH file; for a video use: kire convert %s -o OUT.bvh --emphasis 1", o.input);
    kire_error err;
    kire_error_clear(&err);
    kire_status st = from_vmd ? emph_vmd(&j, &err) : emph_motion(&j, &err);
    kire_emphasis_metrics met;
    memset(&met, 0, sizeof met);
    if (!st && j.out.n_frames == j.rep.base.n_frames) st = kire_emphasis_measure(&j.rep, &j.out, &met, &err);
    if (!st && o.stats) st = kire_emphasis_write_stats(o.stats, o.force, o.input, &o.conv.emphasis, &j.rep, &met, &err);
    if (!st && o.plot) st = emph_plot(&j, &err);
    if (!st && !o.quiet) {
        if (j.from_video) print_silhouette(&o.conv.track, &j.track);
        print_limbs(&j.rep, &met);
        print_penetration(&j.rep);
        if (o.output) fprintf(stderr, "kire: %d frames -> %s\n", j.out.n_frames, o.output);
    }
    kire_emphasis_metrics_free(&met);
    kire_silhouette_track_free(&j.sil);
    if (j.have_rep) kire_emphasis_report_free(&j.rep);
    kire_motion_free(&j.out);
    kire_motion_free(&j.in);
    return st ? fail(&err) : 0;
}

static int cmd_score(int argc, char **argv)
{
    cli_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0) return rc;
    const char *truth = o.truth, *bvh = o.bvh_in, *lm = o.landmarks_in; /* -q: the figures go to stdout regardless */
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
                           "penetration_mm", "floating_mm", "bone_std_mm", "hand_peak_ratio", "hand_turn_jitter_deg",
                           "hand_turn_jitter_true_deg"};
    const double vals[] = {s.mpjpe_mm, s.pa_mpjpe_mm, s.accel_err_mm, s.jitter_mm, s.jitter_true_mm, s.foot_slide_mm,
                           s.penetration_mm, s.floating_mm, s.bone_std_mm, s.hand_peak_ratio, s.hand_turn_jitter_deg,
                           s.hand_turn_jitter_true_deg};
    printf("{\"frames\": %d, \"swapped_frames\": %d, \"twisted_frames\": %d", s.frames, s.swapped_frames, s.twisted_frames);
    for (size_t k = 0; k < sizeof vals / sizeof vals[0]; k++) {
        if (isfinite(vals[k])) printf(", \"%s\": %.3f", names[k], vals[k]);
        else printf(", \"%s\": null", names[k]);
    }
    printf("}\n");
    return 0;
}

static int cmd_render_demo(int argc, char **argv)
{
    cli_opts c;
    int rc = parse_args(argc, argv, &c);
    if (rc >= 0) return rc;
    kire_demo_clip_opts o = c.demo;
    const char *out = c.output;
    int seconds_given = c.seconds_given;
    if (!out) return usage_error("%s needs an output: -o OUT.mp4", argv[1]);
    const char *outs[3] = {out, o.truth_json, o.truth_bvh};
    rc = outputs_collide(o.motion_bvh, outs, 3);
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
    cli_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0 || (rc = need_io(&o, 1)) >= 0) return rc;
    const char *in = o.input, *out = o.output;
    double fps = o.resample_fps;
    int force = o.force;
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

/* ---- kire batch: many clips, one motion each, resumable ---- */

/* s as a JSON string on f. */
static void json_string(FILE *f, const char *s)
{
    static char buf[6 * 4096 + 3];
    kire_json_quote(s, buf, sizeof buf);
    fputs(buf, f);
}

/* DIR/NAME.EXT for a clip: its file name with the extension replaced. */
static int batch_output(const char *dir, const char *clip, const char *ext, char *out, size_t cap)
{
    const char *base = strrchr(clip, '/');
    base = base ? base + 1 : clip;
    const char *dot = strrchr(base, '.');
    int n = dot && dot != base ? (int)(dot - base) : (int)strlen(base);
    return snprintf(out, cap, "%s/%.*s%s", dir, n, base, ext) < (int)cap && n > 0;
}

/* One clip: converted (its outputs placed at once), skipped when done before, or an error line. */
static int batch_clip(const cli_opts *o, const char *clip, const char *ext, int seen_twice)
{
    char out[4096];
    kire_error err;
    kire_error_clear(&err);
    kire_status st = KIRE_OK;
    int done_before = 0;
    kire_convert_summary sum;
    memset(&sum, 0, sizeof sum);
    if (!batch_output(o->output, clip, ext, out, sizeof out))
        st = kire_error_set(&err, KIRE_ERR_ARG, "cannot name an output for '%s'", clip);
    else if (seen_twice)
        st = kire_error_set(&err, KIRE_ERR_ARG, "%s is also the output of an earlier clip of the list: rename one of them", out);
    else if (access(out, F_OK) == 0 && !o->force)
        done_before = 1;
    else {
        kire_convert_opts c = o->conv;
        c.overwrite = o->force;
        kire_output_batch_begin();
        st = kire_convert(clip, out, &c, &sum, &err);
        if (!st) st = kire_output_batch_commit(&err);
        else kire_output_batch_abort();
        if (st == KIRE_ERR_EXISTS && !o->force) { /* another worker placed it first */
            st = KIRE_OK;
            done_before = 1;
        }
    }
    printf("{\"input\":");
    json_string(stdout, clip);
    printf(",\"output\":");
    json_string(stdout, out);
    if (st) {
        printf(",\"status\":\"error\",\"exit\":%d,\"error\":", kire_status_exit_code(st));
        json_string(stdout, err.msg);
    } else if (done_before) {
        printf(",\"status\":\"skipped\"");
    } else {
        printf(",\"status\":\"done\",\"frames\":%d,\"fps\":%.6g,\"frames_with_person\":%lld,\"reprojection_px\":%.2f,"
               "\"seconds\":%.2f", sum.out_frames, sum.fps, (long long)sum.track.frames_with_person, sum.reproj_px, sum.seconds);
    }
    printf("}\n");
    fflush(stdout);
    if (st && !o->quiet) fprintf(stderr, "kire: %s\n", err.msg);
    return st ? kire_status_exit_code(st) : 0;
}

static int cmd_batch(int argc, char **argv)
{
    cli_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0 || (rc = need_io(&o, 1)) >= 0) return rc;
    if (o.conv.overlay_out || o.conv.landmarks_out)
        return usage_error("%s: batch writes one motion per clip; --overlay and --landmarks are for kire convert", "batch");
    struct stat sb;
    if (stat(o.output, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return usage_error("-o %s must be an existing folder: create it first (mkdir -p)", o.output);
    FILE *list = !strcmp(o.input, "-") ? stdin : fopen(o.input, "r");
    if (!list) {
        fprintf(stderr, "kire: cannot read the list %s: %s (one video path a line)\n", o.input, strerror(errno));
        return kire_status_exit_code(KIRE_ERR_IO);
    }
    const char *ext = o.conv.format == KIRE_FORMAT_VMD ? ".vmd" : ".bvh";
    char line[4096];
    char **outs = NULL;
    int n_outs = 0, worst = 0;
    while (fgets(line, sizeof line, list)) {
        size_t n = strcspn(line, "\r\n");
        line[n] = '\0';
        const char *clip = line;
        while (*clip == ' ' || *clip == '\t') clip++;
        if (!*clip || *clip == '#') continue;
        /* Two clips of one list with the same output name: the second is an error, not a skip. */
        char name[4096];
        int twice = 0;
        if (batch_output("", clip, ext, name, sizeof name)) {
            for (int i = 0; i < n_outs && !twice; i++) twice = !strcmp(outs[i], name);
            char **grown = realloc(outs, (size_t)(n_outs + 1) * sizeof *outs);
            if (grown && (grown[n_outs] = strdup(name))) n_outs++;
            if (grown) outs = grown;
        }
        int r = batch_clip(&o, clip, ext, twice);
        if (r && !worst) worst = r;
    }
    for (int i = 0; i < n_outs; i++) free(outs[i]);
    free(outs);
    if (list != stdin) fclose(list);
    return worst;
}

/* ---- kire studio ---- */

static volatile int g_studio_stop = 0;

static void on_studio_signal(int sig)
{
    (void)sig;
    g_studio_stop = 1;
}

static int cmd_studio(int argc, char **argv)
{
#ifdef KIRE_HAVE_STUDIO
    cli_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc >= 0) return rc;
    studio_opts so = {o.host ? o.host : "127.0.0.1", o.port, !o.no_browser, (size_t)((o.max_upload_mb > 0 ? o.max_upload_mb : 2048) * 1048576.0),
                      64, NULL, o.quiet};
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_studio_signal; /* stop serving, then clean up: the uploads' folder is removed */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    kire_error err;
    if (studio_serve(&so, &g_studio_stop, &err)) return fail(&err);
    if (!o.quiet) fprintf(stderr, "kire studio: stopped; the uploads were removed\n");
    return 0;
#else
    (void)argc;
    (void)argv;
    fprintf(stderr, "kire: this kire was built without Kire Studio (install libmicrohttpd-dev and rebuild)\n");
    return kire_status_exit_code(KIRE_ERR_UNSUPPORTED);
#endif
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
    if (!strcmp(argv[1], "batch")) return cmd_batch(argc, argv);
    if (!strcmp(argv[1], "studio")) return cmd_studio(argc, argv);
    return usage_error("unknown command '%s'", argv[1]);
}

int main(int argc, char **argv)
{
    install_signals();
    kire_quiet_backend_logs(); /* FFmpeg's own messages would interleave with Kire's one-line errors */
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
        printf("kire %s\n", kire_version());
        return 0;
    }
    /* kire batch places each clip's outputs as the clip finishes (resumable). */
    if (!strcmp(argv[1], "batch")) {
        g_batch_mode = 1;
        return run_command(argc, argv);
    }
    if (!strcmp(argv[1], "studio")) return run_command(argc, argv); /* outputs are the page's downloads */
    /* Every output of any other command is placed together at its end, or none is. */
    kire_output_batch_begin();
    int rc = run_command(argc, argv);
    kire_error err;
    if (rc == 0 && kire_output_batch_commit(&err)) return fail(&err);
    if (rc != 0) kire_output_batch_abort();
    g_outputs_placed = 1;
    return rc;
}
