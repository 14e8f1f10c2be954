/*
 * session.c — runs a model: owns one float buffer per computed tensor and
 * dispatches to XNNPACK (fast path) and/or the reference kernels.
 */
#define _GNU_SOURCE /* sched_getaffinity */
#include "nn_internal.h"

#include <sched.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

struct kire_nn_session {
    const kire_nn_model *model;
    float **buf;         /* per tensor; constants alias the model's data */
    unsigned char *own;  /* buf[i] allocated by the session */
    int *in_xnn;         /* per operator */
    nn_xnn *xnn;
    kire_nn_backend backend;
    char fallback[KIRE_ERROR_MSG_MAX]; /* why AUTO ran the reference kernels, "" if it did not */
};

int kire_cpus_available(void)
{
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

const char *kire_nn_backend_name(kire_nn_backend b)
{
    switch (b) {
    case KIRE_NN_REFERENCE: return "reference";
    case KIRE_NN_XNNPACK: return "xnnpack";
    default: return "auto";
    }
}

int nn_ensure_buffer(const kire_nn_model *m, int t, float **buf, unsigned char *own)
{
    if (buf[t]) return 1;
    const kire_nn_tensor *kt = &m->tensors[t];
    /* XNNPACK may read a few bytes past a buffer's end (XNN_EXTRA_BYTES = 16). */
    size_t bytes = (kt->count * sizeof(float) + 64 + 63) / 64 * 64;
    buf[t] = aligned_alloc(64, bytes);
    if (!buf[t]) return 0;
    memset(buf[t], 0, bytes);
    own[t] = 1;
    return 1;
}

void kire_nn_session_free(kire_nn_session *s)
{
    if (!s) return;
    nn_xnn_free(s->xnn);
    if (s->buf)
        for (int i = 0; i < s->model->n_tensors; i++)
            if (s->own[i]) free(s->buf[i]);
    free(s->buf);
    free(s->own);
    free(s->in_xnn);
    free(s);
}

kire_status kire_nn_session_create(const kire_nn_model *m, const kire_nn_opts *opts, kire_nn_session **out,
                                   kire_error *err)
{
    *out = NULL;
    kire_nn_opts o = {KIRE_NN_AUTO, 0};
    if (opts) o = *opts;
    /* At most the CPUs this process may run on: more threads only wait for each other. */
    int cpus = kire_cpus_available();
    if (o.threads <= 0 || o.threads > cpus) o.threads = cpus;
    kire_nn_session *s = calloc(1, sizeof *s);
    if (!s) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    s->model = m;
    s->buf = calloc((size_t)m->n_tensors, sizeof *s->buf);
    s->own = calloc((size_t)m->n_tensors, 1);
    s->in_xnn = calloc((size_t)m->n_ops + 1, sizeof *s->in_xnn);
    if (!s->buf || !s->own || !s->in_xnn) goto nomem;
    for (int i = 0; i < m->n_tensors; i++) {
        const kire_nn_tensor *t = &m->tensors[i];
        if (t->is_const) s->buf[i] = t->f32 ? t->f32 : (float *)t->i32;
    }
    /* Only tensors the session itself touches get buffers: with XNNPACK that is
     * the graph's inputs and outputs and whatever the reference tail ops use;
     * XNNPACK plans its internal activations in its own arena. */
    s->backend = KIRE_NN_REFERENCE;
    if (o.backend != KIRE_NN_REFERENCE) {
        kire_error xe;
        kire_status st = nn_xnn_create(m, o.threads, s->buf, s->own, &s->xnn, s->in_xnn, &xe);
        if (st == KIRE_OK) {
            s->backend = KIRE_NN_XNNPACK;
        } else {
            memset(s->in_xnn, 0, (size_t)m->n_ops * sizeof *s->in_xnn);
            snprintf(s->fallback, sizeof s->fallback, "%s", xe.msg);
            if (o.backend == KIRE_NN_XNNPACK) {
                if (err) *err = xe;
                kire_nn_session_free(s);
                return st;
            }
        }
    }
    for (int k = 0; k < m->n_ops; k++) {
        if (s->in_xnn[k]) continue;
        const kire_nn_op *op = &m->ops[k];
        for (int i = 0; i < op->n_in; i++)
            if (op->in[i] >= 0 && !nn_ensure_buffer(m, op->in[i], s->buf, s->own)) goto nomem;
        if (!nn_ensure_buffer(m, op->out[0], s->buf, s->own)) goto nomem;
    }
    for (int i = 0; i < m->n_inputs; i++)
        if (!nn_ensure_buffer(m, m->inputs[i], s->buf, s->own)) goto nomem;
    for (int i = 0; i < m->n_outputs; i++)
        if (!nn_ensure_buffer(m, m->outputs[i], s->buf, s->own)) goto nomem;
    *out = s;
    return KIRE_OK;
nomem:
    kire_nn_session_free(s);
    return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for model activations");
}

float *kire_nn_input(kire_nn_session *s, int i)
{
    if (i < 0 || i >= s->model->n_inputs) return NULL;
    return s->buf[s->model->inputs[i]];
}

const float *kire_nn_output(const kire_nn_session *s, int i)
{
    if (i < 0 || i >= s->model->n_outputs) return NULL;
    return s->buf[s->model->outputs[i]];
}

kire_nn_backend kire_nn_session_backend(const kire_nn_session *s) { return s->backend; }

const char *kire_nn_session_fallback(const kire_nn_session *s) { return s->fallback; }

kire_status kire_nn_run(kire_nn_session *s, kire_error *err)
{
    const kire_nn_model *m = s->model;
    if (s->xnn) {
        kire_status st = nn_xnn_run(s->xnn, err);
        if (st) return st;
    }
    for (int k = 0; k < m->n_ops; k++)
        if (!s->in_xnn[k]) nn_ref_run_op(m, &m->ops[k], s->buf);
    return KIRE_OK;
}
