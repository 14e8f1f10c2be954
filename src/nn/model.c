/*
 * model.c — the in-memory graph: building it, folding load-time constants
 * (fp16 DEQUANTIZE, sparse DENSIFY) and validating every operator's shapes
 * so that the kernels can trust them.
 */
#include "nn_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_TENSOR_ELEMS ((size_t)1 << 28)

float kire_nn_half_to_float(uint16_t h)
{
    uint32_t sign = (uint32_t)(h >> 15) << 31;
    uint32_t exp = (h >> 10) & 0x1f;
    uint32_t man = h & 0x3ff;
    uint32_t bits;
    if (exp == 0) {
        if (man == 0) {
            bits = sign;
        } else { /* subnormal: normalise */
            int e = -1;
            do {
                e++;
                man <<= 1;
            } while (!(man & 0x400));
            man &= 0x3ff;
            bits = sign | ((uint32_t)(127 - 15 - e) << 23) | (man << 13);
        }
    } else if (exp == 31) {
        bits = sign | 0x7f800000u | (man << 13);
    } else {
        bits = sign | ((exp + 127 - 15) << 23) | (man << 13);
    }
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

kire_nn_model *kire_nn_builder_new(void)
{
    return calloc(1, sizeof(kire_nn_model));
}

static void sparsity_free(kire_nn_sparsity *sp)
{
    if (!sp) return;
    for (int i = 0; i < sp->n_levels; i++) {
        free(sp->dims[i].segments);
        free(sp->dims[i].indices);
    }
    free(sp);
}

void kire_nn_model_free(kire_nn_model *m)
{
    if (!m) return;
    for (int i = 0; i < m->n_tensors; i++) {
        free(m->tensors[i].f32);
        free(m->tensors[i].i32);
        sparsity_free(m->tensors[i].sparsity);
    }
    free(m->tensors);
    free(m->ops);
    free(m->file);
    free(m);
}

int nn_add_tensor(kire_nn_model *m, kire_nn_dtype type, int rank, const int *dims)
{
    if (rank < 0 || rank > KIRE_NN_MAX_RANK) return -1;
    if (m->n_tensors == m->cap_tensors) {
        int cap = m->cap_tensors ? 2 * m->cap_tensors : 64;
        kire_nn_tensor *t = realloc(m->tensors, (size_t)cap * sizeof *t);
        if (!t) return -1;
        m->tensors = t;
        m->cap_tensors = cap;
    }
    kire_nn_tensor *t = &m->tensors[m->n_tensors];
    memset(t, 0, sizeof *t);
    t->type = type;
    t->rank = rank;
    t->count = 1;
    for (int i = 0; i < rank; i++) {
        t->dims[i] = dims[i];
        if (dims[i] < 0 || (dims[i] > 0 && t->count > MAX_TENSOR_ELEMS / (size_t)dims[i])) {
            t->count = MAX_TENSOR_ELEMS + 1; /* flagged by validation */
        } else {
            t->count *= (size_t)dims[i];
        }
    }
    snprintf(t->name, sizeof t->name, "t%d", m->n_tensors);
    return m->n_tensors++;
}

int kire_nn_builder_tensor(kire_nn_model *m, int rank, const int *dims, const float *data)
{
    int id = nn_add_tensor(m, KIRE_NN_F32, rank, dims);
    if (id < 0 || !data) return id;
    kire_nn_tensor *t = &m->tensors[id];
    if (t->count > MAX_TENSOR_ELEMS) return -1;
    t->f32 = malloc(t->count * sizeof(float) + 1);
    if (!t->f32) return -1;
    memcpy(t->f32, data, t->count * sizeof(float));
    t->is_const = 1;
    return id;
}

int kire_nn_builder_tensor_i32(kire_nn_model *m, int rank, const int *dims, const int32_t *data)
{
    int id = nn_add_tensor(m, KIRE_NN_I32, rank, dims);
    if (id < 0) return id;
    kire_nn_tensor *t = &m->tensors[id];
    if (t->count > MAX_TENSOR_ELEMS) return -1;
    t->i32 = malloc(t->count * sizeof(int32_t) + 1);
    if (!t->i32) return -1;
    memcpy(t->i32, data, t->count * sizeof(int32_t));
    t->is_const = 1;
    return id;
}

int kire_nn_builder_op(kire_nn_model *m, const kire_nn_op *proto)
{
    if (m->n_ops == m->cap_ops) {
        int cap = m->cap_ops ? 2 * m->cap_ops : 64;
        kire_nn_op *o = realloc(m->ops, (size_t)cap * sizeof *o);
        if (!o) return -1;
        m->ops = o;
        m->cap_ops = cap;
    }
    kire_nn_op *op = &m->ops[m->n_ops];
    *op = *proto;
    if (op->stride_h <= 0) op->stride_h = 1;
    if (op->stride_w <= 0) op->stride_w = 1;
    if (op->dilation_h <= 0) op->dilation_h = 1;
    if (op->dilation_w <= 0) op->dilation_w = 1;
    return m->n_ops++;
}

/* ---- constant folding ---- */

typedef struct densify_ctx {
    const kire_nn_sparsity *sp;
    const kire_nn_tensor *t;
    const uint8_t *values;
    size_t n_values, next_value;
    float *dest;
    int orig_rank;
    int block_size[KIRE_NN_MAX_RANK];
    int idx[2 * KIRE_NN_MAX_RANK];
} densify_ctx;

static float value_at(const kire_nn_tensor *t, const uint8_t *p, size_t i)
{
    if (t->type == KIRE_NN_F16) {
        uint16_t h;
        memcpy(&h, p + 2 * i, 2);
        return kire_nn_half_to_float(h);
    }
    float f;
    memcpy(&f, p + 4 * i, 4);
    return f;
}

static int densify_level(densify_ctx *c, int level, int prev_idx)
{
    const kire_nn_sparsity *sp = c->sp;
    if (level == sp->n_levels) {
        int orig[KIRE_NN_MAX_RANK] = {0};
        int i = 0;
        for (; i < c->orig_rank; i++) orig[sp->traversal_order[i]] = c->idx[i];
        for (; i < sp->n_levels; i++) {
            int b = sp->traversal_order[i] - c->orig_rank;
            int d = sp->block_map[b];
            orig[d] = orig[d] * c->block_size[b] + c->idx[i];
        }
        size_t flat = 0;
        for (int d = 0; d < c->orig_rank; d++) {
            if (orig[d] < 0 || orig[d] >= c->t->dims[d]) return -1;
            flat = flat * (size_t)c->t->dims[d] + (size_t)orig[d];
        }
        if (c->next_value >= c->n_values) return -1;
        c->dest[flat] = value_at(c->t, c->values, c->next_value++);
        return 0;
    }
    const kire_nn_sparse_dim *dm = &sp->dims[level];
    if (dm->format == 0) {
        for (int i = 0; i < dm->dense_size; i++) {
            c->idx[level] = i;
            if (densify_level(c, level + 1, prev_idx * dm->dense_size + i)) return -1;
        }
        return 0;
    }
    if (prev_idx < 0 || prev_idx + 1 >= dm->n_segments) return -1;
    int a = dm->segments[prev_idx], b = dm->segments[prev_idx + 1];
    if (a < 0 || b < a || b > dm->n_indices) return -1;
    for (int i = a; i < b; i++) {
        c->idx[level] = dm->indices[i];
        if (densify_level(c, level + 1, i)) return -1;
    }
    return 0;
}

static kire_status densify(const kire_nn_tensor *t, float *dest, kire_error *err)
{
    const kire_nn_sparsity *sp = t->sparsity;
    densify_ctx c;
    memset(&c, 0, sizeof c);
    c.sp = sp;
    c.t = t;
    c.values = t->raw;
    size_t esz = t->type == KIRE_NN_F16 ? 2 : 4;
    c.n_values = t->raw_bytes / esz;
    c.dest = dest;
    c.orig_rank = t->rank;
    if (sp->n_levels < t->rank || sp->n_levels - t->rank != sp->n_block_map ||
        sp->n_levels > 2 * KIRE_NN_MAX_RANK)
        return kire_error_set(err, KIRE_ERR_MODEL, "sparse tensor %s: inconsistent levels", t->name);
    int seen[2 * KIRE_NN_MAX_RANK] = {0};
    for (int i = 0; i < sp->n_levels; i++) {
        int o = sp->traversal_order[i];
        if (o < 0 || o >= sp->n_levels || seen[o]++ || (i < t->rank && o >= t->rank))
            return kire_error_set(err, KIRE_ERR_MODEL, "sparse tensor %s: bad traversal order", t->name);
        if (sp->dims[i].format == 0 && (sp->dims[i].dense_size <= 0 || sp->dims[i].dense_size > (1 << 24)))
            return kire_error_set(err, KIRE_ERR_MODEL, "sparse tensor %s: bad dense size", t->name);
        if (i >= t->rank) {
            int b = o - t->rank;
            if (b < 0 || b >= sp->n_block_map || sp->block_map[b] < 0 || sp->block_map[b] >= t->rank)
                return kire_error_set(err, KIRE_ERR_MODEL, "sparse tensor %s: bad block map", t->name);
            c.block_size[b] = sp->dims[i].format == 0 ? sp->dims[i].dense_size : 1;
        }
    }
    memset(dest, 0, t->count * sizeof(float));
    if (densify_level(&c, 0, 0) || c.next_value != c.n_values)
        return kire_error_set(err, KIRE_ERR_MODEL, "sparse tensor %s: indices out of range", t->name);
    return KIRE_OK;
}

/* Makes t->f32 hold the tensor's value as float (from f32/f16 raw or sparse). */
static kire_status const_to_f32(kire_nn_tensor *t, kire_error *err)
{
    if (t->f32) return KIRE_OK;
    if (!t->is_const)
        return kire_error_set(err, KIRE_ERR_MODEL, "tensor %s is not constant", t->name);
    if (t->type != KIRE_NN_F32 && t->type != KIRE_NN_F16)
        return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "tensor %s: constant type %d not supported",
                              t->name, (int)t->type);
    t->f32 = malloc(t->count * sizeof(float) + 1);
    if (!t->f32) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory for tensor %s", t->name);
    if (t->sparsity) return densify(t, t->f32, err);
    size_t esz = t->type == KIRE_NN_F16 ? 2 : 4;
    if (t->raw_bytes != t->count * esz)
        return kire_error_set(err, KIRE_ERR_MODEL, "tensor %s: buffer holds %zu bytes, shape needs %zu",
                              t->name, t->raw_bytes, t->count * esz);
    for (size_t i = 0; i < t->count; i++) t->f32[i] = value_at(t, t->raw, i);
    return KIRE_OK;
}

static kire_status const_to_i32(kire_nn_tensor *t, kire_error *err)
{
    if (t->i32) return KIRE_OK;
    if (!t->is_const || t->type != KIRE_NN_I32)
        return kire_error_set(err, KIRE_ERR_MODEL, "tensor %s must be a constant int32", t->name);
    if (t->raw_bytes != t->count * 4)
        return kire_error_set(err, KIRE_ERR_MODEL, "tensor %s: bad int32 buffer size", t->name);
    t->i32 = malloc(t->count * sizeof(int32_t) + 1);
    if (!t->i32) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    memcpy(t->i32, t->raw, t->count * 4);
    return KIRE_OK;
}

/* ---- shape validation ---- */

static int same_pad(int in, int k, int s, int d, int *before, int *after, int *out)
{
    int eff = (k - 1) * d + 1;
    *out = (in + s - 1) / s;
    int total = (*out - 1) * s + eff - in;
    if (total < 0) total = 0;
    *before = total / 2;
    *after = total - *before;
    return *out > 0;
}

static int valid_out(int in, int k, int s, int d, int *out)
{
    int eff = (k - 1) * d + 1;
    if (in < eff) return 0;
    *out = (in - eff) / s + 1;
    return 1;
}

#define CHECK(cond, ...)                                                  \
    do {                                                                  \
        if (!(cond)) return kire_error_set(err, KIRE_ERR_MODEL, __VA_ARGS__); \
    } while (0)

static int is4d(const kire_nn_tensor *t) { return t->rank == 4 && t->dims[0] == 1; }

/* CONV_2D and DEPTHWISE_CONV_2D operator k: operands, shapes and geometry (kernel sizes, padding, FLOPs kept in op and m). */
static kire_status check_conv(kire_nn_model *m, int k, kire_nn_op *op, kire_nn_tensor *x, kire_nn_tensor *y, kire_error *err)
{
    kire_status st;
    CHECK(op->n_in >= 2 && op->in[1] >= 0, "conv %d: no filter", k);
    kire_nn_tensor *w = &m->tensors[op->in[1]];
    if ((st = const_to_f32(w, err))) return st;
    CHECK(is4d(x) && is4d(y) && w->rank == 4, "conv %d: tensors must be 4-D NHWC", k);
    int C = x->dims[3], O = y->dims[3], KH = w->dims[1], KW = w->dims[2];
    if (op->code == KIRE_OP_CONV_2D) {
        CHECK(w->dims[0] == O && w->dims[3] == C, "conv %d: filter shape does not match channels", k);
    } else {
        CHECK(w->dims[0] == 1 && w->dims[3] == O && O % C == 0, "depthwise conv %d: filter shape mismatch", k);
        op->depth_multiplier = O / C;
    }
    if (op->n_in >= 3 && op->in[2] >= 0) {
        kire_nn_tensor *b = &m->tensors[op->in[2]];
        if ((st = const_to_f32(b, err))) return st;
        CHECK(b->count == (size_t)O, "conv %d: bias size mismatch", k);
    }
    CHECK(op->stride_h <= 64 && op->stride_w <= 64 && op->dilation_h <= 64 && op->dilation_w <= 64,
          "conv %d: stride/dilation out of range", k);
    int oh, ow;
    if (op->padding == KIRE_PAD_SAME) {
        CHECK(same_pad(x->dims[1], KH, op->stride_h, op->dilation_h, &op->pad_top, &op->pad_bottom, &oh) &&
              same_pad(x->dims[2], KW, op->stride_w, op->dilation_w, &op->pad_left, &op->pad_right, &ow),
              "conv %d: bad geometry", k);
    } else {
        op->pad_top = op->pad_bottom = op->pad_left = op->pad_right = 0;
        CHECK(valid_out(x->dims[1], KH, op->stride_h, op->dilation_h, &oh) &&
              valid_out(x->dims[2], KW, op->stride_w, op->dilation_w, &ow), "conv %d: kernel larger than input", k);
    }
    CHECK(y->dims[1] == oh && y->dims[2] == ow, "conv %d: output shape mismatch", k);
    op->filter_h = KH;
    op->filter_w = KW;
    double macs = (double)oh * ow * O * KH * KW * (op->code == KIRE_OP_CONV_2D ? C : 1);
    m->flops += 2 * macs;
    
    return KIRE_OK;
}

/* MAX_POOL_2D operator k: operands, shapes and geometry (kernel sizes, padding, FLOPs kept in op and m). */
static kire_status check_max_pool(kire_nn_model *m, int k, kire_nn_op *op, kire_nn_tensor *x, kire_nn_tensor *y, kire_error *err)
{
    CHECK(is4d(x) && is4d(y) && x->dims[3] == y->dims[3], "max pool %d: shape mismatch", k);
    CHECK(op->filter_h >= 1 && op->filter_w >= 1 && op->filter_h <= 64 && op->filter_w <= 64 &&
          op->stride_h <= 64 && op->stride_w <= 64, "max pool %d: bad window", k);
    int oh, ow;
    if (op->padding == KIRE_PAD_SAME) {
        CHECK(same_pad(x->dims[1], op->filter_h, op->stride_h, 1, &op->pad_top, &op->pad_bottom, &oh) &&
              same_pad(x->dims[2], op->filter_w, op->stride_w, 1, &op->pad_left, &op->pad_right, &ow),
              "max pool %d: bad geometry", k);
    } else {
        op->pad_top = op->pad_bottom = op->pad_left = op->pad_right = 0;
        CHECK(valid_out(x->dims[1], op->filter_h, op->stride_h, 1, &oh) &&
              valid_out(x->dims[2], op->filter_w, op->stride_w, 1, &ow), "max pool %d: window larger than input", k);
    }
    CHECK(y->dims[1] == oh && y->dims[2] == ow, "max pool %d: output shape mismatch", k);
    
    return KIRE_OK;
}

/* add operator k: operands, shapes and geometry (kernel sizes, padding, FLOPs kept in op and m). */
static kire_status check_add(kire_nn_model *m, int k, kire_nn_op *op, kire_nn_tensor *x, kire_nn_tensor *y, kire_error *err)
{
    kire_status st;
    CHECK(op->n_in == 2 && op->in[1] >= 0, "add %d: needs two inputs", k);
    kire_nn_tensor *b = &m->tensors[op->in[1]];
    if (b->is_const && (st = const_to_f32(b, err))) return st;
    if (x->is_const && (st = const_to_f32(x, err))) return st;
    CHECK(b->type == KIRE_NN_F32 || b->is_const, "add %d: input type", k);
    CHECK(x->rank <= y->rank && b->rank <= y->rank, "add %d: rank mismatch", k);
    for (int d = 0; d < y->rank; d++) {
        int ax = d - (y->rank - x->rank), bx = d - (y->rank - b->rank);
        int da = ax >= 0 ? x->dims[ax] : 1, db = bx >= 0 ? b->dims[bx] : 1;
        int want = da > db ? da : db;
        CHECK((da == want || da == 1) && (db == want || db == 1) && y->dims[d] == want,
              "add %d: shapes do not broadcast", k);
    }
    
    return KIRE_OK;
}

/* pad operator k: operands, shapes and geometry (kernel sizes, padding, FLOPs kept in op and m). */
static kire_status check_pad(kire_nn_model *m, int k, kire_nn_op *op, kire_nn_tensor *x, kire_nn_tensor *y, kire_error *err)
{
    kire_status st;
    CHECK(op->n_in >= 2 && op->in[1] >= 0, "pad %d: no paddings", k);
    kire_nn_tensor *p = &m->tensors[op->in[1]];
    if ((st = const_to_i32(p, err))) return st;
    CHECK(p->count == (size_t)(2 * x->rank) && x->rank == y->rank, "pad %d: paddings shape", k);
    for (int d = 0; d < x->rank; d++) {
        int a = p->i32[2 * d], b = p->i32[2 * d + 1];
        CHECK(a >= 0 && b >= 0 && a <= 4096 && b <= 4096 && y->dims[d] == x->dims[d] + a + b,
              "pad %d: output shape mismatch", k);
        op->pads[d][0] = a;
        op->pads[d][1] = b;
    }
    
    return KIRE_OK;
}

/* resize operator k: operands, shapes and geometry (kernel sizes, padding, FLOPs kept in op and m). */
static kire_status check_resize(kire_nn_model *m, int k, kire_nn_op *op, kire_nn_tensor *x, kire_nn_tensor *y, kire_error *err)
{
    kire_status st;
    CHECK(is4d(x) && is4d(y) && x->dims[3] == y->dims[3], "resize %d: shape mismatch", k);
    if (op->n_in >= 2 && op->in[1] >= 0) {
        kire_nn_tensor *s = &m->tensors[op->in[1]];
        if ((st = const_to_i32(s, err))) return st;
        CHECK(s->count == 2 && s->i32[0] == y->dims[1] && s->i32[1] == y->dims[2], "resize %d: size mismatch", k);
    }
    CHECK(!(op->align_corners && op->half_pixel_centers), "resize %d: align_corners with half_pixel_centers", k);
    
    return KIRE_OK;
}

/* depth_to_space operator k: operands, shapes and geometry (kernel sizes, padding, FLOPs kept in op and m). */
static kire_status check_depth_to_space(kire_nn_model *m, int k, kire_nn_op *op, kire_nn_tensor *x, kire_nn_tensor *y, kire_error *err)
{
    int b = op->block_size;
    CHECK(is4d(x) && is4d(y) && b >= 1 && b <= 64, "depth-to-space %d: bad block size", k);
    CHECK(x->dims[3] % (b * b) == 0 && y->dims[1] == x->dims[1] * b && y->dims[2] == x->dims[2] * b &&
          y->dims[3] == x->dims[3] / (b * b), "depth-to-space %d: shape mismatch", k);
    
    return KIRE_OK;
}

/* concat operator k: operands, shapes and geometry (kernel sizes, padding, FLOPs kept in op and m). */
static kire_status check_concat(kire_nn_model *m, int k, kire_nn_op *op, kire_nn_tensor *x, kire_nn_tensor *y, kire_error *err)
{
    kire_status st;
    int r = y->rank;
    int axis = op->axis < 0 ? op->axis + r : op->axis;
    CHECK(axis >= 0 && axis < r, "concat %d: bad axis", k);
    op->axis = axis;
    int sum = 0;
    for (int i = 0; i < op->n_in; i++) {
        CHECK(op->in[i] >= 0, "concat %d: missing input", k);
        kire_nn_tensor *t = &m->tensors[op->in[i]];
        CHECK(t->rank == r && t->type == KIRE_NN_F32, "concat %d: rank mismatch", k);
        if (t->is_const && (st = const_to_f32(t, err))) return st;
        for (int d = 0; d < r; d++)
            if (d != axis) CHECK(t->dims[d] == y->dims[d], "concat %d: shape mismatch", k);
        sum += t->dims[axis];
    }
    CHECK(sum == y->dims[axis], "concat %d: output size mismatch", k);
    
    return KIRE_OK;
}

static kire_status validate_op(kire_nn_model *m, int k, kire_error *err)
{
    kire_nn_op *op = &m->ops[k];
    for (int i = 0; i < op->n_in; i++)
        CHECK(op->in[i] >= -1 && op->in[i] < m->n_tensors, "operator %d: bad input index", k);
    for (int i = 0; i < op->n_out; i++)
        CHECK(op->out[i] >= 0 && op->out[i] < m->n_tensors, "operator %d: bad output index", k);
    CHECK(op->n_in >= 1 && op->n_out == 1 && op->in[0] >= 0, "operator %d: wrong number of inputs/outputs", k);
    kire_nn_tensor *x = &m->tensors[op->in[0]];
    kire_nn_tensor *y = &m->tensors[op->out[0]];
    CHECK(!y->is_const, "operator %d writes a constant tensor", k);
    CHECK(x->type == KIRE_NN_F32 && y->type == KIRE_NN_F32, "operator %d: only float32 activations are supported", k);
    CHECK((int)op->act >= 0 && op->act <= KIRE_ACT_RELU6, "operator %d: unsupported fused activation %d", k, (int)op->act);
    kire_status st = KIRE_OK;
    switch (op->code) {
    case KIRE_OP_CONV_2D:
    case KIRE_OP_DEPTHWISE_CONV_2D: st = check_conv(m, k, op, x, y, err); break;
    case KIRE_OP_MAX_POOL_2D: st = check_max_pool(m, k, op, x, y, err); break;
    case KIRE_OP_ADD: st = check_add(m, k, op, x, y, err); break;
    case KIRE_OP_PAD: st = check_pad(m, k, op, x, y, err); break;
    case KIRE_OP_RESIZE_BILINEAR: st = check_resize(m, k, op, x, y, err); break;
    case KIRE_OP_RESHAPE:
        CHECK(x->count == y->count, "reshape %d: element count changes", k);
        break;
    case KIRE_OP_LOGISTIC:
        CHECK(x->count == y->count && x->rank == y->rank, "logistic %d: shape mismatch", k);
        break;
    case KIRE_OP_DEPTH_TO_SPACE: st = check_depth_to_space(m, k, op, x, y, err); break;
    case KIRE_OP_CONCATENATION: st = check_concat(m, k, op, x, y, err); break;
    default:
        return kire_error_set(err, KIRE_ERR_UNSUPPORTED, "operator %d: opcode %d is not supported", k, (int)op->code);
    }
    if (st) return st;
    /* Only the constant operands above may be constant; the main input must be computed or a graph input. */
    if (op->code != KIRE_OP_ADD && op->code != KIRE_OP_CONCATENATION)
        CHECK(!x->is_const, "operator %d: constant main input is not supported", k);
    return KIRE_OK;
}

kire_status nn_finish(kire_nn_model *m, kire_error *err)
{
    /* Fold load-time operators into constants, keep compute operators. */
    int w = 0;
    kire_status st;
    for (int k = 0; k < m->n_ops; k++) {
        kire_nn_op *op = &m->ops[k];
        if (op->code == KIRE_OP_DEQUANTIZE || op->code == KIRE_OP_DENSIFY) {
            CHECK(op->n_in == 1 && op->n_out == 1 && op->in[0] >= 0 && op->in[0] < m->n_tensors &&
                  op->out[0] >= 0 && op->out[0] < m->n_tensors, "operator %d: bad operands", k);
            kire_nn_tensor *x = &m->tensors[op->in[0]], *y = &m->tensors[op->out[0]];
            if (!x->is_const)
                return kire_error_set(err, KIRE_ERR_UNSUPPORTED,
                                      "operator %d: %s of a computed tensor is not supported", k,
                                      op->code == KIRE_OP_DENSIFY ? "DENSIFY" : "DEQUANTIZE");
            CHECK(x->count == y->count && !y->is_const && x->rank == y->rank, "operator %d: shape mismatch", k);
            for (int d = 0; d < x->rank; d++) CHECK(x->dims[d] == y->dims[d], "operator %d: shape mismatch", k);
            if ((st = const_to_f32(x, err))) return st;
            y->f32 = malloc(y->count * sizeof(float) + 1);
            if (!y->f32) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
            memcpy(y->f32, x->f32, y->count * sizeof(float));
            y->is_const = 1;
            y->type = KIRE_NN_F32;
            continue;
        }
        m->ops[w++] = *op;
    }
    m->n_ops = w;
    for (int i = 0; i < m->n_tensors; i++)
        CHECK(m->tensors[i].count <= MAX_TENSOR_ELEMS, "tensor %d is too large or has a negative size", i);
    CHECK(m->n_inputs >= 1 && m->n_outputs >= 1, "model has no inputs or outputs");
    for (int i = 0; i < m->n_inputs; i++) {
        CHECK(m->inputs[i] >= 0 && m->inputs[i] < m->n_tensors, "bad input index");
        CHECK(m->tensors[m->inputs[i]].type == KIRE_NN_F32 && !m->tensors[m->inputs[i]].is_const, "inputs must be float32");
    }
    for (int i = 0; i < m->n_outputs; i++)
        CHECK(m->outputs[i] >= 0 && m->outputs[i] < m->n_tensors, "bad output index");
    /* Each computed tensor must be written exactly once, before it is read. */
    unsigned char *ready = calloc((size_t)m->n_tensors, 1);
    if (!ready) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    for (int i = 0; i < m->n_tensors; i++) ready[i] = (unsigned char)m->tensors[i].is_const;
    for (int i = 0; i < m->n_inputs; i++) ready[m->inputs[i]] = 1;
    m->flops = 0;
    for (int k = 0; k < m->n_ops; k++) {
        if ((st = validate_op(m, k, err))) {
            free(ready);
            return st;
        }
        kire_nn_op *op = &m->ops[k];
        for (int i = 0; i < op->n_in; i++) {
            if (op->in[i] < 0) continue;
            if (!ready[op->in[i]]) {
                free(ready);
                return kire_error_set(err, KIRE_ERR_MODEL, "operator %d reads tensor %d before it is written", k, op->in[i]);
            }
        }
        if (ready[op->out[0]]) {
            free(ready);
            return kire_error_set(err, KIRE_ERR_MODEL, "operator %d overwrites tensor %d", k, op->out[0]);
        }
        ready[op->out[0]] = 1;
    }
    for (int i = 0; i < m->n_outputs; i++) {
        if (!ready[m->outputs[i]]) {
            free(ready);
            return kire_error_set(err, KIRE_ERR_MODEL, "output %d is never computed", i);
        }
    }
    free(ready);
    return KIRE_OK;
}

kire_status kire_nn_builder_finish(kire_nn_model *m, int n_in, const int *in, int n_out, const int *out,
                                   kire_error *err)
{
    if (n_in < 1 || n_in > KIRE_NN_MAX_IO || n_out < 1 || n_out > KIRE_NN_MAX_IO)
        return kire_error_set(err, KIRE_ERR_ARG, "bad number of graph inputs/outputs");
    m->n_inputs = n_in;
    m->n_outputs = n_out;
    memcpy(m->inputs, in, (size_t)n_in * sizeof(int));
    memcpy(m->outputs, out, (size_t)n_out * sizeof(int));
    return nn_finish(m, err);
}

int kire_nn_model_find_output(const kire_nn_model *m, const char *name)
{
    for (int i = 0; i < m->n_outputs; i++)
        if (strcmp(m->tensors[m->outputs[i]].name, name) == 0) return i;
    return -1;
}
