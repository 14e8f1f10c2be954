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
#include <unistd.h>

#include "kire/convert.h"
#include "kire/landmarks.h"
#include "kire/render.h"
#include "kire/video.h"

#define KIRE_VERSION "0.1.0"

static volatile sig_atomic_t g_stop = 0;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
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
    if (g_stop) return 1;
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

static int fail(const kire_error *e)
{
    fprintf(stderr, "kire: %s\n", e->msg);
    return kire_status_exit_code(e->code);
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
           "  kire convert INPUT -o OUT.bvh [options]      video to character motion (BVH)\n"
           "  kire landmarks INPUT -o OUT.json [options]   3D body landmarks per frame\n"
           "  kire render-demo -o OUT.mp4 [--truth T.json] [--truth-bvh T.bvh] [--seconds S] [--size WxH]\n"
           "                                               render Kire's built-in demo clip\n\n"
           "options:\n"
           "  -o, --output PATH     output file (written atomically)\n"
           "  --model lite|full|heavy  pose model (default full)\n"
           "  --start S, --end S    process only this part of the clip (seconds)\n"
           "  --force               overwrite an existing output file\n"
           "  --models DIR          folder with the BlazePose models (default: set-up's folder, or $KIRE_MODEL_DIR)\n"
           "  --threads N           CPU threads for inference (default: all cores)\n"
           "  --backend auto|xnnpack|reference  inference kernels (default auto)\n"
           "  --timestep MS         feed the smoothing filters a fixed step (MediaPipe test harness: 33.333)\n"
           "  --static              detect on every frame, no tracking or smoothing\n"
           "convert only:\n"
           "  --overlay OUT.mp4     also write the video with the fitted skeleton drawn on it\n"
           "  --landmarks OUT.json  also write the landmarks (as kire landmarks)\n"
           "  --fov DEG             camera field of view across the longer image side (default 60)\n"
           "  --fps N               BVH frame rate (default: the video's)\n"
           "  --units cm|m          BVH length unit (default cm)\n"
           "  --in-place            keep the hips over the origin (no travel)\n"
           "  -q, --quiet           no progress bar or summary\n"
           "  -h, --help, --version\n",
           KIRE_VERSION);
}

typedef struct cli_opts {
    const char *cmd;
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
    if (errno || end == s || *end) return 0;
    *out = v;
    return 1;
}

/* Returns -1 on success, else an exit code. */
static int parse_common(int argc, char **argv, cli_opts *o)
{
    memset(o, 0, sizeof *o);
    o->cmd = argv[1];
    kire_track_opts_default(&o->track);
    kire_convert_opts_default(&o->conv);
    int is_convert = !strcmp(argv[1], "convert");
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_VAL                                                     \
    do {                                                             \
        if (!val) return usage_error("option %s needs a value", a); \
        i++;                                                         \
    } while (0)
        if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            NEED_VAL;
            o->output = val;
        } else if (!strcmp(a, "--model")) {
            NEED_VAL;
            if (!strcmp(val, "lite")) o->track.pose.model = KIRE_POSE_LITE;
            else if (!strcmp(val, "full")) o->track.pose.model = KIRE_POSE_FULL;
            else if (!strcmp(val, "heavy")) o->track.pose.model = KIRE_POSE_HEAVY;
            else return usage_error("--model must be lite, full or heavy, not '%s'", val);
        } else if (!strcmp(a, "--start") || !strcmp(a, "--end") || !strcmp(a, "--timestep")) {
            NEED_VAL;
            double d;
            if (!parse_double(val, &d) || d < 0) return usage_error("bad time value '%s'", val);
            if (!strcmp(a, "--start")) o->track.start = d;
            else if (!strcmp(a, "--end")) o->track.end = d;
            else o->track.fixed_timestep = d / 1000.0;
        } else if (!strcmp(a, "--models")) {
            NEED_VAL;
            o->track.pose.model_dir = val;
        } else if (!strcmp(a, "--threads")) {
            NEED_VAL;
            double d;
            if (!parse_double(val, &d) || d < 1 || d > 256) return usage_error("--threads needs 1..256, not '%s'", val);
            o->track.pose.threads = (int)d;
        } else if (!strcmp(a, "--backend")) {
            NEED_VAL;
            if (!strcmp(val, "auto")) o->track.pose.backend = KIRE_NN_AUTO;
            else if (!strcmp(val, "xnnpack")) o->track.pose.backend = KIRE_NN_XNNPACK;
            else if (!strcmp(val, "reference")) o->track.pose.backend = KIRE_NN_REFERENCE;
            else return usage_error("--backend must be auto, xnnpack or reference, not '%s'", val);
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
        } else if (is_convert && !strcmp(a, "--in-place")) {
            o->conv.in_place = 1;
        } else if (!strcmp(a, "--static")) {
            o->track.pose.static_image_mode = 1;
        } else if (!strcmp(a, "--force") || !strcmp(a, "-f")) {
            o->force = 1;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            o->quiet = 1;
        } else if (a[0] == '-' && a[1]) {
            return usage_error("unknown option %s", a);
        } else if (!o->input) {
            o->input = a;
        } else {
            return usage_error("unexpected argument '%s'", a);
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
    if (kire_output_check(o.output, o.force, &err)) return fail(&err);
    landmarks_job job = {.output = o.output, .input = o.input, .model = kire_pose_model_name(o.track.pose.model),
                         .force = o.force};
    progress_state ps = {!o.quiet && isatty(2), -1};
    o.track.progress = progress_cb;
    o.track.progress_user = &ps;
    o.track.on_frame = write_frame;
    o.track.frame_user = &job;
    install_signals();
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
    install_signals();
    kire_convert_summary sum;
    kire_status st = kire_convert(o.input, o.output, &o.conv, &sum, &err);
    if (ps.show) fputc('\n', stderr);
    if (st) return fail(&err);
    if (!o.quiet) {
        fprintf(stderr, "kire: %lld frames, person found in %lld (frames %d-%d), %d BVH frames at %.3g fps, "
                        "hips travelled %.2f m, %.1f s -> %s\n",
                (long long)sum.track.frames, (long long)sum.track.frames_with_person, sum.fit.first_frame,
                sum.fit.last_frame, sum.out_frames, sum.fps, sum.fit.root_travel, sum.seconds, o.output);
        if (o.conv.overlay_out) fprintf(stderr, "kire: overlay -> %s\n", o.conv.overlay_out);
        if (o.conv.landmarks_out) fprintf(stderr, "kire: landmarks -> %s\n", o.conv.landmarks_out);
    }
    return 0;
}

static int cmd_render_demo(int argc, char **argv)
{
    kire_demo_clip_opts o;
    kire_demo_clip_opts_default(&o);
    const char *out = NULL;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        double d;
        if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && val) {
            out = argv[++i];
        } else if (!strcmp(a, "--truth") && val) {
            o.truth_json = argv[++i];
        } else if (!strcmp(a, "--truth-bvh") && val) {
            o.truth_bvh = argv[++i];
        } else if (!strcmp(a, "--seconds") && val) {
            if (!parse_double(argv[++i], &d) || d <= 0 || d > 600) return usage_error("--seconds needs 0..600, not '%s'", argv[i]);
            o.seconds = d;
        } else if (!strcmp(a, "--size") && val) {
            int w, h;
            if (sscanf(argv[++i], "%dx%d", &w, &h) != 2 || w < 64 || h < 64 || w > 3840 || h > 2160)
                return usage_error("--size needs WxH between 64x64 and 3840x2160, not '%s'", argv[i]);
            o.width = w;
            o.height = h;
        } else if (!strcmp(a, "--force") || !strcmp(a, "-f")) {
            o.overwrite = 1;
        } else {
            return usage_error("render-demo: unexpected argument '%s'", a);
        }
    }
    if (!out) return usage_error("%s needs an output: -o OUT.mp4", argv[1]);
    kire_error err;
    if (kire_render_demo_clip(out, &o, &err)) return fail(&err);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        print_help();
        return argc < 2 ? 2 : 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("kire %s\n", KIRE_VERSION);
        return 0;
    }
    if (!strcmp(argv[1], "landmarks")) return cmd_landmarks(argc, argv);
    if (!strcmp(argv[1], "convert")) return cmd_convert(argc, argv);
    if (!strcmp(argv[1], "render-demo")) return cmd_render_demo(argc, argv);
    return usage_error("unknown command '%s'", argv[1]);
}
