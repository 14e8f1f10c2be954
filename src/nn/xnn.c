/*
 * xnn.c — the fast path: the model's operators as an XNNPACK subgraph (the
 * CPU backend MediaPipe itself uses). The only module that talks to
 * XNNPACK. Operators XNNPACK lacks (Debian's 2022 build has no
 * concatenate) run afterwards on the reference kernels, reading the
 * subgraph's outputs.
 */
#include "nn_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef KIRE_HAVE_XNNPACK
#include <pthreadpool.h>
#include <xnnpack.h>

/* With a thread pool the model has two runtimes over the same buffers: one
 * on the pool and one on the caller's thread alone. pthreadpool's workers
 * spin while they wait, so next to a busy process the pool can be many
 * times slower than one thread. Each run is timed and the faster runtime
 * is used (the pool only when clearly faster); the other is tried again now
 * and then (after 16 runs, then twice as long each time it loses, up to
 * 1024), so the choice follows the load. Set up on a busy machine, a model
 * starts alone. */
enum { XNN_POOL = 0, XNN_ALONE = 1 };

struct nn_xnn {
    xnn_subgraph_t subgraph;
    xnn_runtime_t runtime[2]; /* [XNN_POOL] NULL without a pool */
    pthreadpool_t pool;
    int n_ext;
    struct xnn_external_value *ext;
    double seconds[2];        /* running mean time of a run on each runtime */
    int timed[2];             /* runs timed on each */
    int use;                  /* the runtime in use */
    int busy_start;           /* the machine was busy when the model was set up: alone first */
    int until_probe, probe_gap;
};

int nn_xnn_available(void) { return xnn_initialize(NULL) == xnn_status_success; }

static void act_range(kire_nn_act a, float *lo, float *hi)
{
    *lo = -INFINITY;
    *hi = INFINITY;
    if (a == KIRE_ACT_RELU) *lo = 0;
    if (a == KIRE_ACT_RELU6) {
        *lo = 0;
        *hi = 6;
    }
    if (a == KIRE_ACT_RELU_N1_TO_1) {
        *lo = -1;
        *hi = 1;
    }
}

static int op_maps(const kire_nn_op *op)
{
    switch (op->code) {
    case KIRE_OP_CONV_2D:
    case KIRE_OP_DEPTHWISE_CONV_2D:
    case KIRE_OP_MAX_POOL_2D:
    case KIRE_OP_ADD:
    case KIRE_OP_PAD:
    case KIRE_OP_DEPTH_TO_SPACE:
    case KIRE_OP_RESHAPE:
    case KIRE_OP_LOGISTIC:
        return 1;
    case KIRE_OP_RESIZE_BILINEAR:
        return 1;
    default:
        return 0;
    }
}

void nn_xnn_free(nn_xnn *x)
{
    if (!x) return;
    for (int r = 0; r < 2; r++)
        if (x->runtime[r]) xnn_delete_runtime(x->runtime[r]);
    if (x->subgraph) xnn_delete_subgraph(x->subgraph);
    if (x->pool) pthreadpool_destroy(x->pool);
    free(x->ext);
    free(x);
}

#define XCHECK(call, what)                                                                   \
    do {                                                                                     \
        if ((call) != xnn_status_success) {                                                  \
            st = kire_error_set(err, KIRE_ERR_BACKEND, "XNNPACK rejected %s (operator %d)", what, k); \
            goto fail;                                                                       \
        }                                                                                    \
    } while (0)

/* How many CPUs the rest of the machine keeps busy right now: the processes
 * runnable (Linux's /proc/loadavg), less this one. Not the load averages:
 * they lag a minute behind a machine that has just gone quiet. */
static double other_load(void)
{
    double now = 0;
    FILE *f = fopen("/proc/loadavg", "r");
    if (f) {
        int running = 0, total = 0;
        if (fscanf(f, "%*f %*f %*f %d/%d", &running, &total) == 2) now = running - 1;
        fclose(f);
    }
    return now;
}

kire_status nn_xnn_create(const kire_nn_model *m, int threads, float **buf, unsigned char *own, nn_xnn **out,
                          int *in_xnn, kire_error *err)
{
    *out = NULL;
    if (xnn_initialize(NULL) != xnn_status_success)
        return kire_error_set(err, KIRE_ERR_BACKEND, "XNNPACK failed to initialise on this CPU");
    kire_status st = KIRE_OK;
    int k = -1;
    nn_xnn *x = calloc(1, sizeof *x);
    /* where[t]: 1 = produced inside the subgraph (or a graph input), 2 = by a tail op. */
    unsigned char *where = calloc((size_t)m->n_tensors, 1);
    uint32_t *vid = malloc((size_t)m->n_tensors * sizeof *vid);
    unsigned char *ext_out = calloc((size_t)m->n_tensors, 1);
    if (!x || !where || !vid || !ext_out) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto fail;
    }
    for (int i = 0; i < m->n_tensors; i++) vid[i] = XNN_INVALID_VALUE_ID;
    for (int i = 0; i < m->n_inputs; i++) where[m->inputs[i]] = 1;
    /* Partition: an operator goes to XNNPACK when it maps and all its computed inputs are already there. */
    for (k = 0; k < m->n_ops; k++) {
        const kire_nn_op *op = &m->ops[k];
        int ok = op_maps(op);
        for (int i = 0; i < op->n_in && ok; i++) {
            int t = op->in[i];
            if (t >= 0 && !m->tensors[t].is_const && where[t] != 1) ok = 0;
        }
        if (op->code == KIRE_OP_ADD && (m->tensors[op->in[0]].is_const && m->tensors[op->in[1]].is_const)) ok = 0;
        in_xnn[k] = ok;
        where[op->out[0]] = ok ? 1 : 2;
        if (!ok)
            for (int i = 0; i < op->n_in; i++)
                if (op->in[i] >= 0 && where[op->in[i]] == 1 && !m->tensors[op->in[i]].is_const) ext_out[op->in[i]] = 1;
    }
    for (int i = 0; i < m->n_outputs; i++)
        if (where[m->outputs[i]] == 1) ext_out[m->outputs[i]] = 1;

    XCHECK(xnn_create_subgraph((uint32_t)m->n_tensors, 0, &x->subgraph), "the subgraph");
    k = -1;
    int n_ext = 0;
    for (int t = 0; t < m->n_tensors; t++) {
        const kire_nn_tensor *kt = &m->tensors[t];
        int used = where[t] == 1;
        if (kt->is_const) {
            used = 0;
            for (int j = 0; j < m->n_ops && !used; j++) {
                if (!in_xnn[j]) continue;
                for (int i = 0; i < m->ops[j].n_in; i++)
                    if (m->ops[j].in[i] == t && (m->ops[j].code != KIRE_OP_PAD && m->ops[j].code != KIRE_OP_RESIZE_BILINEAR))
                        used = 1;
            }
        }
        if (!used || (kt->is_const && !kt->f32)) continue;
        size_t dims[KIRE_NN_MAX_RANK];
        for (int d = 0; d < kt->rank; d++) dims[d] = (size_t)kt->dims[d];
        uint32_t flags = 0;
        int is_input = 0;
        for (int i = 0; i < m->n_inputs; i++)
            if (m->inputs[i] == t) is_input = 1;
        if (is_input) flags |= XNN_VALUE_FLAG_EXTERNAL_INPUT;
        if (ext_out[t]) flags |= XNN_VALUE_FLAG_EXTERNAL_OUTPUT;
        if (flags) n_ext++;
        XCHECK(xnn_define_tensor_value(x->subgraph, xnn_datatype_fp32, (size_t)kt->rank, dims,
                                       kt->is_const ? kt->f32 : NULL, (uint32_t)t, flags, &vid[t]),
               "a tensor");
    }
    for (k = 0; k < m->n_ops; k++) {
        if (!in_xnn[k]) continue;
        const kire_nn_op *op = &m->ops[k];
        const kire_nn_tensor *xt = &m->tensors[op->in[0]], *yt = &m->tensors[op->out[0]];
        float lo, hi;
        act_range(op->act, &lo, &hi);
        uint32_t in = vid[op->in[0]], o = vid[op->out[0]];
        uint32_t bias = op->n_in > 2 && op->in[2] >= 0 ? vid[op->in[2]] : XNN_INVALID_VALUE_ID;
        switch (op->code) {
        case KIRE_OP_CONV_2D:
            XCHECK(xnn_define_convolution_2d(x->subgraph, (uint32_t)op->pad_top, (uint32_t)op->pad_right,
                                             (uint32_t)op->pad_bottom, (uint32_t)op->pad_left, (uint32_t)op->filter_h,
                                             (uint32_t)op->filter_w, (uint32_t)op->stride_h, (uint32_t)op->stride_w,
                                             (uint32_t)op->dilation_h, (uint32_t)op->dilation_w, 1,
                                             (size_t)xt->dims[3], (size_t)yt->dims[3], lo, hi, in, vid[op->in[1]], bias,
                                             o, 0),
                   "a convolution");
            break;
        case KIRE_OP_DEPTHWISE_CONV_2D:
            XCHECK(xnn_define_depthwise_convolution_2d(
                       x->subgraph, (uint32_t)op->pad_top, (uint32_t)op->pad_right, (uint32_t)op->pad_bottom,
                       (uint32_t)op->pad_left, (uint32_t)op->filter_h, (uint32_t)op->filter_w, (uint32_t)op->stride_h,
                       (uint32_t)op->stride_w, (uint32_t)op->dilation_h, (uint32_t)op->dilation_w,
                       (uint32_t)op->depth_multiplier, (size_t)xt->dims[3], lo, hi, in, vid[op->in[1]], bias, o, 0),
                   "a depthwise convolution");
            break;
        case KIRE_OP_MAX_POOL_2D:
            if (op->filter_h == 1 && op->filter_w == 1 && op->stride_h == 1 && op->stride_w == 1) {
                XCHECK(xnn_define_clamp(x->subgraph, lo, hi, in, o, 0), "a 1x1 pool");
            } else {
                XCHECK(xnn_define_max_pooling_2d(x->subgraph, (uint32_t)op->pad_top, (uint32_t)op->pad_right,
                                                 (uint32_t)op->pad_bottom, (uint32_t)op->pad_left,
                                                 (uint32_t)op->filter_h, (uint32_t)op->filter_w,
                                                 (uint32_t)op->stride_h, (uint32_t)op->stride_w, 1, 1, lo, hi, in, o,
                                                 0),
                       "a max pool");
            }
            break;
        case KIRE_OP_ADD:
            XCHECK(xnn_define_add2(x->subgraph, lo, hi, in, vid[op->in[1]], o, 0), "an add");
            break;
        case KIRE_OP_PAD: {
            size_t pre[KIRE_NN_MAX_RANK], post[KIRE_NN_MAX_RANK];
            for (int d = 0; d < xt->rank; d++) {
                pre[d] = (size_t)op->pads[d][0];
                post[d] = (size_t)op->pads[d][1];
            }
            XCHECK(xnn_define_static_constant_pad(x->subgraph, pre, post, 0.0f, in, o, 0), "a pad");
            break;
        }
        case KIRE_OP_RESIZE_BILINEAR: {
            uint32_t flags = op->align_corners ? XNN_FLAG_ALIGN_CORNERS
                             : op->half_pixel_centers ? 0 : XNN_FLAG_TENSORFLOW_LEGACY_MODE;
            XCHECK(xnn_define_static_resize_bilinear_2d(x->subgraph, (size_t)yt->dims[1], (size_t)yt->dims[2], in, o,
                                                        flags),
                   "a bilinear resize");
            break;
        }
        case KIRE_OP_DEPTH_TO_SPACE:
            XCHECK(xnn_define_depth_to_space(x->subgraph, in, o, (uint32_t)op->block_size, 0), "a depth-to-space");
            break;
        case KIRE_OP_RESHAPE: {
            size_t dims[KIRE_NN_MAX_RANK];
            for (int d = 0; d < yt->rank; d++) dims[d] = (size_t)yt->dims[d];
            XCHECK(xnn_define_static_reshape(x->subgraph, (size_t)yt->rank, dims, in, o, 0), "a reshape");
            break;
        }
        case KIRE_OP_LOGISTIC:
            XCHECK(xnn_define_sigmoid(x->subgraph, in, o, 0), "a sigmoid");
            break;
        default:
            break;
        }
    }
    k = -1;
    if (threads > 1) x->pool = pthreadpool_create((size_t)threads);
    /* Workers sleep in the kernel between runs, not spin through the rest of the frame's work. */
    if (x->pool) XCHECK(xnn_create_runtime_v2(x->subgraph, x->pool, XNN_FLAG_YIELD_WORKERS, &x->runtime[XNN_POOL]), "the runtime");
    XCHECK(xnn_create_runtime_v2(x->subgraph, NULL, 0, &x->runtime[XNN_ALONE]), "the runtime");
    x->use = x->pool ? XNN_POOL : XNN_ALONE;
    x->probe_gap = 16;
    /* Fewer than 1.5 CPUs left over by the rest of the machine: start alone and try the pool only
     * as a probe, after 64 runs. */
    if (x->pool && threads - other_load() < 1.5) {
        x->use = XNN_ALONE;
        x->busy_start = 1;
        x->probe_gap = x->until_probe = 64;
    }
    x->ext = calloc((size_t)n_ext + 1, sizeof *x->ext);
    if (!x->ext) {
        st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
        goto fail;
    }
    for (int t = 0; t < m->n_tensors; t++) {
        if (vid[t] == XNN_INVALID_VALUE_ID || m->tensors[t].is_const) continue;
        int is_input = 0;
        for (int i = 0; i < m->n_inputs; i++)
            if (m->inputs[i] == t) is_input = 1;
        if (!is_input && !ext_out[t]) continue;
        if (!nn_ensure_buffer(m, t, buf, own)) {
            st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for model activations");
            goto fail;
        }
        x->ext[x->n_ext].id = vid[t];
        x->ext[x->n_ext].data = buf[t];
        x->n_ext++;
    }
    for (int r = 0; r < 2; r++)
        if (x->runtime[r]) XCHECK(xnn_setup_runtime(x->runtime[r], (size_t)x->n_ext, x->ext), "the runtime buffers");
    free(where);
    free(vid);
    free(ext_out);
    *out = x;
    return KIRE_OK;
fail:
    free(where);
    free(vid);
    free(ext_out);
    nn_xnn_free(x);
    return st;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Which runtime runs next: each one's first two runs are timed (the very
 * first is a warm-up and only seeds the mean), then the faster is used and
 * the other probed once every probe_gap runs. */
static int pick_runtime(nn_xnn *x)
{
    if (!x->pool) return XNN_ALONE;
    if (x->busy_start) { /* alone until the first probe, which then times the pool twice */
        if (x->timed[XNN_ALONE] < 2 || (x->timed[XNN_POOL] == 0 && --x->until_probe > 0)) return XNN_ALONE;
        if (x->timed[XNN_POOL] < 2) return XNN_POOL;
        x->busy_start = 0;
        x->until_probe = x->probe_gap;
    }
    for (int r = 0; r < 2; r++)
        if (x->timed[r] < 2) return r;
    if (--x->until_probe <= 0) return 1 - x->use;
    return x->use;
}

static void record_run(nn_xnn *x, int r, double sec)
{
    if (!x->pool) return;
    x->seconds[r] = x->timed[r] < 2 ? sec : 0.7 * x->seconds[r] + 0.3 * sec;
    x->timed[r]++;
    if (x->timed[0] < 2 || x->timed[1] < 2) return;
    /* The pool only when clearly faster: on a loaded machine its runs that are about as fast on
     * average have a long tail (a worker descheduled mid-run costs a whole time slice). */
    int best = x->seconds[XNN_POOL] < 0.8 * x->seconds[XNN_ALONE] ? XNN_POOL : XNN_ALONE;
    if (r != x->use) { /* a probe */
        if (best == r) x->probe_gap = 16; /* the load changed: switch */
        else if (x->probe_gap < 1024) x->probe_gap *= 2;
        x->until_probe = x->probe_gap;
    }
    if (best != x->use) x->until_probe = x->probe_gap;
    x->use = best;
}

kire_status nn_xnn_run(nn_xnn *x, kire_error *err)
{
    int r = pick_runtime(x);
    double t0 = x->pool ? now_seconds() : 0;
    if (xnn_invoke_runtime(x->runtime[r]) != xnn_status_success)
        return kire_error_set(err, KIRE_ERR_BACKEND, "XNNPACK failed to run the model");
    if (x->pool) record_run(x, r, now_seconds() - t0);
    return KIRE_OK;
}

#else /* !KIRE_HAVE_XNNPACK */

int nn_xnn_available(void) { return 0; }
kire_status nn_xnn_create(const kire_nn_model *m, int threads, float **buf, unsigned char *own, nn_xnn **out,
                          int *in_xnn, kire_error *err)
{
    (void)m; (void)threads; (void)buf; (void)in_xnn;
    *out = NULL;
    return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "this build of Kire has no XNNPACK");
}
kire_status nn_xnn_run(nn_xnn *x, kire_error *err)
{
    (void)x;
    return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "this build of Kire has no XNNPACK");
}
void nn_xnn_free(nn_xnn *x) { (void)x; }
#endif

