/*
 * ops_ref.c — plain-C reference kernels, one per operator. NHWC float32,
 * batch 1. Written for clarity and exactness; the fast path is checked
 * against these.
 */
#include "nn_internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static float act_apply(float v, kire_nn_act a)
{
    switch (a) {
    case KIRE_ACT_RELU: return v < 0 ? 0 : v;
    case KIRE_ACT_RELU6: return v < 0 ? 0 : (v > 6 ? 6 : v);
    case KIRE_ACT_RELU_N1_TO_1: return v < -1 ? -1 : (v > 1 ? 1 : v);
    default: return v;
    }
}

static void conv2d(const kire_nn_op *op, const kire_nn_tensor *x, const kire_nn_tensor *y, const kire_nn_tensor *w,
                   const float *in, const float *filt, const float *bias, float *out, double *acc)
{
    const int H = x->dims[1], W = x->dims[2], C = x->dims[3];
    const int OH = y->dims[1], OW = y->dims[2], O = y->dims[3];
    const int KH = w->dims[1], KW = w->dims[2];
    for (int oy = 0; oy < OH; oy++) {
        for (int ox = 0; ox < OW; ox++) {
            float *o = out + ((size_t)oy * OW + ox) * O;
            for (int oc = 0; oc < O; oc++) acc[oc] = bias ? bias[oc] : 0.0;
            for (int ky = 0; ky < KH; ky++) {
                int iy = oy * op->stride_h - op->pad_top + ky * op->dilation_h;
                if (iy < 0 || iy >= H) continue;
                for (int kx = 0; kx < KW; kx++) {
                    int ix = ox * op->stride_w - op->pad_left + kx * op->dilation_w;
                    if (ix < 0 || ix >= W) continue;
                    const float *ip = in + ((size_t)iy * W + ix) * C;
                    for (int oc = 0; oc < O; oc++) {
                        const float *fp = filt + (((size_t)oc * KH + ky) * KW + kx) * C;
                        double s = 0;
                        for (int c = 0; c < C; c++) s += (double)ip[c] * fp[c];
                        acc[oc] += s;
                    }
                }
            }
            for (int oc = 0; oc < O; oc++) o[oc] = act_apply((float)acc[oc], op->act);
        }
    }
}

static void depthwise(const kire_nn_op *op, const kire_nn_tensor *x, const kire_nn_tensor *y, const kire_nn_tensor *w,
                      const float *in, const float *filt, const float *bias, float *out)
{
    const int H = x->dims[1], W = x->dims[2], C = x->dims[3];
    const int OH = y->dims[1], OW = y->dims[2], O = y->dims[3];
    const int KH = w->dims[1], KW = w->dims[2];
    const int M = op->depth_multiplier;
    for (int oy = 0; oy < OH; oy++) {
        for (int ox = 0; ox < OW; ox++) {
            float *o = out + ((size_t)oy * OW + ox) * O;
            for (int oc = 0; oc < O; oc++) o[oc] = bias ? bias[oc] : 0.0f;
            for (int ky = 0; ky < KH; ky++) {
                int iy = oy * op->stride_h - op->pad_top + ky * op->dilation_h;
                if (iy < 0 || iy >= H) continue;
                for (int kx = 0; kx < KW; kx++) {
                    int ix = ox * op->stride_w - op->pad_left + kx * op->dilation_w;
                    if (ix < 0 || ix >= W) continue;
                    const float *ip = in + ((size_t)iy * W + ix) * C;
                    const float *fp = filt + ((size_t)ky * KW + kx) * O;
                    for (int oc = 0; oc < O; oc++) o[oc] += ip[oc / M] * fp[oc];
                }
            }
            for (int oc = 0; oc < O; oc++) o[oc] = act_apply(o[oc], op->act);
        }
    }
}

static void max_pool(const kire_nn_op *op, const kire_nn_tensor *x, const kire_nn_tensor *y, const float *in,
                     float *out)
{
    const int H = x->dims[1], W = x->dims[2], C = x->dims[3];
    const int OH = y->dims[1], OW = y->dims[2];
    for (int oy = 0; oy < OH; oy++)
        for (int ox = 0; ox < OW; ox++)
            for (int c = 0; c < C; c++) {
                float m = -FLT_MAX;
                for (int ky = 0; ky < op->filter_h; ky++) {
                    int iy = oy * op->stride_h - op->pad_top + ky;
                    if (iy < 0 || iy >= H) continue;
                    for (int kx = 0; kx < op->filter_w; kx++) {
                        int ix = ox * op->stride_w - op->pad_left + kx;
                        if (ix < 0 || ix >= W) continue;
                        float v = in[((size_t)iy * W + ix) * C + c];
                        if (v > m) m = v;
                    }
                }
                out[((size_t)oy * OW + ox) * C + c] = act_apply(m, op->act);
            }
}

static void add(const kire_nn_op *op, const kire_nn_tensor *a, const kire_nn_tensor *b, const kire_nn_tensor *y,
                const float *pa, const float *pb, float *out)
{
    if (a->count == y->count && b->count == y->count) {
        for (size_t i = 0; i < y->count; i++) out[i] = act_apply(pa[i] + pb[i], op->act);
        return;
    }
    /* General broadcast: strides of a and b aligned to y's rank (0 on broadcast axes). */
    int r = y->rank;
    size_t sa[KIRE_NN_MAX_RANK], sb[KIRE_NN_MAX_RANK];
    size_t ta = 1, tb = 1;
    for (int d = r - 1; d >= 0; d--) {
        int ax = d - (r - a->rank), bx = d - (r - b->rank);
        int da = ax >= 0 ? a->dims[ax] : 1, db = bx >= 0 ? b->dims[bx] : 1;
        sa[d] = da == 1 ? 0 : ta;
        sb[d] = db == 1 ? 0 : tb;
        ta *= (size_t)da;
        tb *= (size_t)db;
    }
    int idx[KIRE_NN_MAX_RANK] = {0};
    for (size_t i = 0; i < y->count; i++) {
        size_t ia = 0, ib = 0;
        for (int d = 0; d < r; d++) {
            ia += (size_t)idx[d] * sa[d];
            ib += (size_t)idx[d] * sb[d];
        }
        out[i] = act_apply(pa[ia] + pb[ib], op->act);
        for (int d = r - 1; d >= 0; d--) {
            if (++idx[d] < y->dims[d]) break;
            idx[d] = 0;
        }
    }
}

static void pad(const kire_nn_op *op, const kire_nn_tensor *x, const kire_nn_tensor *y, const float *in, float *out)
{
    memset(out, 0, y->count * sizeof(float));
    /* Iterate over x, writing at the shifted position in y. */
    int r = x->rank;
    size_t ys[KIRE_NN_MAX_RANK];
    size_t s = 1;
    for (int d = r - 1; d >= 0; d--) {
        ys[d] = s;
        s *= (size_t)y->dims[d];
    }
    if (x->count == 0) return;
    int inner = r > 0 ? x->dims[r - 1] : 1;
    int idx[KIRE_NN_MAX_RANK] = {0};
    for (size_t i = 0; i < x->count; i += (size_t)inner) {
        size_t o = 0;
        for (int d = 0; d < r; d++) o += (size_t)(idx[d] + op->pads[d][0]) * ys[d];
        memcpy(out + o, in + i, (size_t)inner * sizeof(float));
        for (int d = r - 2; d >= 0; d--) {
            if (++idx[d] < x->dims[d]) break;
            idx[d] = 0;
        }
    }
}

/* TFLite's ResizeBilinear (reference_ops), all three coordinate modes. */
static void resize_bilinear(const kire_nn_op *op, const kire_nn_tensor *x, const kire_nn_tensor *y, const float *in,
                            float *out)
{
    const int H = x->dims[1], W = x->dims[2], C = x->dims[3];
    const int OH = y->dims[1], OW = y->dims[2];
    float sh = (float)H / OH, sw = (float)W / OW;
    if (op->align_corners && OH > 1) sh = (float)(H - 1) / (OH - 1);
    if (op->align_corners && OW > 1) sw = (float)(W - 1) / (OW - 1);
    for (int oy = 0; oy < OH; oy++) {
        float fy = op->half_pixel_centers ? (oy + 0.5f) * sh - 0.5f : oy * sh;
        int y0 = (int)floorf(fy);
        float ly = fy - (float)y0;
        if (y0 < 0) y0 = 0;
        int y1 = (int)ceilf(fy);
        if (y1 > H - 1) y1 = H - 1;
        if (y0 > H - 1) y0 = H - 1;
        if (y1 < 0) y1 = 0;
        for (int ox = 0; ox < OW; ox++) {
            float fx = op->half_pixel_centers ? (ox + 0.5f) * sw - 0.5f : ox * sw;
            int x0 = (int)floorf(fx);
            float lx = fx - (float)x0;
            if (x0 < 0) x0 = 0;
            int x1 = (int)ceilf(fx);
            if (x1 > W - 1) x1 = W - 1;
            if (x0 > W - 1) x0 = W - 1;
            if (x1 < 0) x1 = 0;
            const float *p00 = in + ((size_t)y0 * W + x0) * C, *p01 = in + ((size_t)y0 * W + x1) * C;
            const float *p10 = in + ((size_t)y1 * W + x0) * C, *p11 = in + ((size_t)y1 * W + x1) * C;
            float *o = out + ((size_t)oy * OW + ox) * C;
            for (int c = 0; c < C; c++) {
                float top = p00[c] + (p01[c] - p00[c]) * lx;
                float bot = p10[c] + (p11[c] - p10[c]) * lx;
                o[c] = top + (bot - top) * ly;
            }
        }
    }
}

static void depth_to_space(const kire_nn_op *op, const kire_nn_tensor *x, const kire_nn_tensor *y, const float *in,
                           float *out)
{
    const int H = x->dims[1], W = x->dims[2], C = x->dims[3];
    const int b = op->block_size, OC = y->dims[3], OW = y->dims[2];
    for (int h = 0; h < H; h++)
        for (int w = 0; w < W; w++)
            for (int by = 0; by < b; by++)
                for (int bx = 0; bx < b; bx++) {
                    const float *src = in + ((size_t)h * W + w) * C + (size_t)(by * b + bx) * OC;
                    float *dst = out + ((size_t)(h * b + by) * OW + (w * b + bx)) * OC;
                    memcpy(dst, src, (size_t)OC * sizeof(float));
                }
}

static void concat(const kire_nn_model *m, const kire_nn_op *op, float *const *buf, float *out)
{
    const kire_nn_tensor *y = &m->tensors[op->out[0]];
    size_t outer = 1, inner = 1;
    for (int d = 0; d < op->axis; d++) outer *= (size_t)y->dims[d];
    for (int d = op->axis + 1; d < y->rank; d++) inner *= (size_t)y->dims[d];
    size_t yrow = (size_t)y->dims[op->axis] * inner;
    size_t off = 0;
    for (int i = 0; i < op->n_in; i++) {
        const kire_nn_tensor *t = &m->tensors[op->in[i]];
        size_t row = (size_t)t->dims[op->axis] * inner;
        for (size_t o = 0; o < outer; o++) {
            float *dst = out + o * yrow + off;
            const float *src = buf[op->in[i]] + o * row;
            for (size_t k = 0; k < row; k++) dst[k] = act_apply(src[k], op->act);
        }
        off += row;
    }
}

void nn_ref_run_op(const kire_nn_model *m, const kire_nn_op *op, float *const *buf)
{
    const kire_nn_tensor *x = &m->tensors[op->in[0]], *y = &m->tensors[op->out[0]];
    const float *in = buf[op->in[0]];
    float *out = buf[op->out[0]];
    switch (op->code) {
    case KIRE_OP_CONV_2D:
    {
        /* Accumulate in double: the reference is the exact yardstick for the fast path. */
        double *acc = malloc((size_t)y->dims[3] * sizeof *acc);
        if (!acc) break;
        conv2d(op, x, y, &m->tensors[op->in[1]], in, buf[op->in[1]],
               op->n_in > 2 && op->in[2] >= 0 ? buf[op->in[2]] : NULL, out, acc);
        free(acc);
    }
        break;
    case KIRE_OP_DEPTHWISE_CONV_2D:
        depthwise(op, x, y, &m->tensors[op->in[1]], in, buf[op->in[1]],
                  op->n_in > 2 && op->in[2] >= 0 ? buf[op->in[2]] : NULL, out);
        break;
    case KIRE_OP_MAX_POOL_2D: max_pool(op, x, y, in, out); break;
    case KIRE_OP_ADD: add(op, x, &m->tensors[op->in[1]], y, in, buf[op->in[1]], out); break;
    case KIRE_OP_PAD: pad(op, x, y, in, out); break;
    case KIRE_OP_RESIZE_BILINEAR: resize_bilinear(op, x, y, in, out); break;
    case KIRE_OP_DEPTH_TO_SPACE: depth_to_space(op, x, y, in, out); break;
    case KIRE_OP_RESHAPE: memcpy(out, in, y->count * sizeof(float)); break;
    case KIRE_OP_LOGISTIC:
        for (size_t i = 0; i < y->count; i++) out[i] = 1.0f / (1.0f + expf(-in[i]));
        break;
    case KIRE_OP_CONCATENATION: concat(m, op, buf, out); break;
    default: break; /* rejected at validation */
    }
}
