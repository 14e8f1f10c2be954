/*
 * tflite.c — reads the TFLite flatbuffer format (schema v3) into a
 * kire_nn_model. Every offset, length and index taken from the file is
 * bounds-checked before use, so a truncated or hostile file yields
 * KIRE_ERR_MODEL, never an out-of-bounds read.
 *
 * Flatbuffer layout reminders: a table starts with an int32 offset back to
 * its vtable (vtable = table - soffset); the vtable holds u16 sizes then one
 * u16 field offset per field (0 = absent). Offsets to sub-objects are u32,
 * relative to where they are stored. Vectors are a u32 length then elements.
 */
#include "nn_internal.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

typedef struct fb {
    const uint8_t *p;
    size_t n;
    int bad;
} fb;

typedef struct fbt { /* a table */
    size_t pos, vt;
    unsigned vt_size, t_size;
} fbt;

typedef struct fbv { /* a vector */
    size_t data; /* first element */
    uint32_t len;
} fbv;

static uint32_t rd32(const fb *b, size_t at)
{
    uint32_t v;
    memcpy(&v, b->p + at, 4);
    return v;
}
static uint16_t rd16(const fb *b, size_t at)
{
    uint16_t v;
    memcpy(&v, b->p + at, 2);
    return v;
}

static int fb_table(fb *b, size_t pos, fbt *t)
{
    if (b->bad || pos > b->n || b->n - pos < 4 || (pos & 3)) goto bad;
    int32_t so;
    uint32_t u = rd32(b, pos);
    memcpy(&so, &u, 4);
    int64_t vt = (int64_t)pos - (int64_t)so;
    if (vt < 0 || (uint64_t)vt > b->n - 4 || (vt & 1)) goto bad;
    t->pos = pos;
    t->vt = (size_t)vt;
    t->vt_size = rd16(b, t->vt);
    t->t_size = rd16(b, t->vt + 2);
    if (t->vt_size < 4 || (t->vt_size & 1) || t->vt + t->vt_size > b->n || t->t_size < 4 ||
        t->t_size > b->n - pos)
        goto bad;
    return 1;
bad:
    b->bad = 1;
    return 0;
}

/* Offset of a field inside the table, 0 if absent; marks bad if it overruns. */
static size_t fb_field(fb *b, const fbt *t, int field, size_t width)
{
    size_t e = 4 + 2 * (size_t)field;
    if (b->bad || e + 2 > t->vt_size) return 0;
    unsigned off = rd16(b, t->vt + e);
    if (!off) return 0;
    if (off + width > t->t_size) {
        b->bad = 1;
        return 0;
    }
    return t->pos + off;
}

static int64_t fb_int(fb *b, const fbt *t, int field, int width, int is_signed, int64_t dflt)
{
    size_t at = fb_field(b, t, field, (size_t)width);
    if (!at) return dflt;
    if (width == 1) return is_signed ? (int8_t)b->p[at] : b->p[at];
    if (width == 2) {
        uint16_t v = rd16(b, at);
        return is_signed ? (int16_t)v : v;
    }
    uint32_t v = rd32(b, at);
    return is_signed ? (int64_t)(int32_t)v : (int64_t)v;
}

static int fb_deref(fb *b, size_t at, size_t *target)
{
    uint64_t t = (uint64_t)at + rd32(b, at);
    if (t >= b->n) {
        b->bad = 1;
        return 0;
    }
    *target = (size_t)t;
    return 1;
}

static int fb_sub_table(fb *b, const fbt *t, int field, fbt *out)
{
    size_t at = fb_field(b, t, field, 4), target;
    if (!at) return 0;
    return fb_deref(b, at, &target) && fb_table(b, target, out);
}

static int fb_vector(fb *b, const fbt *t, int field, size_t elem, fbv *v)
{
    v->len = 0;
    v->data = 0;
    size_t at = fb_field(b, t, field, 4), target;
    if (!at) return 0;
    if (!fb_deref(b, at, &target) || b->n - target < 4) {
        b->bad = 1;
        return 0;
    }
    uint32_t len = rd32(b, target);
    if ((uint64_t)len * elem > b->n - target - 4) {
        b->bad = 1;
        return 0;
    }
    v->len = len;
    v->data = target + 4;
    return 1;
}

static int fb_vec_table(fb *b, const fbv *v, uint32_t i, fbt *out)
{
    size_t target;
    if (i >= v->len) return 0;
    return fb_deref(b, v->data + 4 * (size_t)i, &target) && fb_table(b, target, out);
}

static int32_t fb_vec_i32(const fb *b, const fbv *v, uint32_t i)
{
    return (int32_t)rd32(b, v->data + 4 * (size_t)i);
}

static void fb_string(fb *b, const fbt *t, int field, char *dst, size_t cap)
{
    fbv v;
    dst[0] = '\0';
    if (!fb_vector(b, t, field, 1, &v)) return;
    size_t n = v.len < cap - 1 ? v.len : cap - 1;
    memcpy(dst, b->p + v.data, n);
    dst[n] = '\0';
}

/* Reads a SparseIndexVector union (Int32Vector / Uint16Vector / Uint8Vector) as int32. */
static int read_index_vector(fb *b, const fbt *dm, int type_field, int value_field, int32_t **out, int *n)
{
    int type = (int)fb_int(b, dm, type_field, 1, 0, 0);
    fbt vt;
    *out = NULL;
    *n = 0;
    if (type == 0) return 1;
    if (!fb_sub_table(b, dm, value_field, &vt)) return 0;
    size_t esz = type == 1 ? 4 : type == 2 ? 2 : type == 3 ? 1 : 0;
    if (!esz) return 0;
    fbv v;
    if (!fb_vector(b, &vt, 0, esz, &v)) return 0;
    *out = malloc((size_t)v.len * sizeof(int32_t) + 1);
    if (!*out) return 0;
    for (uint32_t i = 0; i < v.len; i++) {
        size_t at = v.data + esz * i;
        (*out)[i] = esz == 4 ? (int32_t)rd32(b, at) : esz == 2 ? (int32_t)rd16(b, at) : (int32_t)b->p[at];
    }
    *n = (int)v.len;
    return 1;
}

static int read_sparsity(fb *b, const fbt *st, kire_nn_sparsity **out)
{
    kire_nn_sparsity *sp = calloc(1, sizeof *sp);
    if (!sp) return 0;
    *out = sp;
    fbv to, bm, dims;
    fb_vector(b, st, 0, 4, &to);
    fb_vector(b, st, 1, 4, &bm);
    fb_vector(b, st, 2, 4, &dims);
    if (b->bad || to.len == 0 || to.len > 2 * KIRE_NN_MAX_RANK || bm.len > KIRE_NN_MAX_RANK || dims.len != to.len)
        return 0;
    sp->n_levels = (int)to.len;
    for (uint32_t i = 0; i < to.len; i++) sp->traversal_order[i] = fb_vec_i32(b, &to, i);
    sp->n_block_map = (int)bm.len;
    for (uint32_t i = 0; i < bm.len; i++) sp->block_map[i] = fb_vec_i32(b, &bm, i);
    for (uint32_t i = 0; i < dims.len; i++) {
        fbt dm;
        if (!fb_vec_table(b, &dims, i, &dm)) return 0;
        kire_nn_sparse_dim *d = &sp->dims[i];
        d->format = (int)fb_int(b, &dm, 0, 1, 1, 0);
        d->dense_size = (int)fb_int(b, &dm, 1, 4, 1, 0);
        if (d->format != 0 && d->format != 1) return 0;
        if (d->format == 1) {
            if (!read_index_vector(b, &dm, 2, 3, &d->segments, &d->n_segments)) return 0;
            if (!read_index_vector(b, &dm, 4, 5, &d->indices, &d->n_indices)) return 0;
        }
    }
    return !b->bad;
}

/* Operator options, by opcode (the union type byte is not needed). */
static void read_options(fb *b, const fbt *opt, kire_nn_op *op)
{
    switch (op->code) {
    case KIRE_OP_CONV_2D:
        op->padding = (kire_nn_padding)fb_int(b, opt, 0, 1, 1, 0);
        op->stride_w = (int)fb_int(b, opt, 1, 4, 1, 1);
        op->stride_h = (int)fb_int(b, opt, 2, 4, 1, 1);
        op->act = (kire_nn_act)fb_int(b, opt, 3, 1, 1, 0);
        op->dilation_w = (int)fb_int(b, opt, 4, 4, 1, 1);
        op->dilation_h = (int)fb_int(b, opt, 5, 4, 1, 1);
        break;
    case KIRE_OP_DEPTHWISE_CONV_2D:
        op->padding = (kire_nn_padding)fb_int(b, opt, 0, 1, 1, 0);
        op->stride_w = (int)fb_int(b, opt, 1, 4, 1, 1);
        op->stride_h = (int)fb_int(b, opt, 2, 4, 1, 1);
        op->depth_multiplier = (int)fb_int(b, opt, 3, 4, 1, 1);
        op->act = (kire_nn_act)fb_int(b, opt, 4, 1, 1, 0);
        op->dilation_w = (int)fb_int(b, opt, 5, 4, 1, 1);
        op->dilation_h = (int)fb_int(b, opt, 6, 4, 1, 1);
        break;
    case KIRE_OP_MAX_POOL_2D:
        op->padding = (kire_nn_padding)fb_int(b, opt, 0, 1, 1, 0);
        op->stride_w = (int)fb_int(b, opt, 1, 4, 1, 1);
        op->stride_h = (int)fb_int(b, opt, 2, 4, 1, 1);
        op->filter_w = (int)fb_int(b, opt, 3, 4, 1, 1);
        op->filter_h = (int)fb_int(b, opt, 4, 4, 1, 1);
        op->act = (kire_nn_act)fb_int(b, opt, 5, 1, 1, 0);
        break;
    case KIRE_OP_ADD:
        op->act = (kire_nn_act)fb_int(b, opt, 0, 1, 1, 0);
        break;
    case KIRE_OP_CONCATENATION:
        op->axis = (int)fb_int(b, opt, 0, 4, 1, 0);
        op->act = (kire_nn_act)fb_int(b, opt, 1, 1, 1, 0);
        break;
    case KIRE_OP_RESIZE_BILINEAR:
        op->align_corners = (int)fb_int(b, opt, 2, 1, 0, 0);
        op->half_pixel_centers = (int)fb_int(b, opt, 3, 1, 0, 0);
        break;
    case KIRE_OP_DEPTH_TO_SPACE:
        op->block_size = (int)fb_int(b, opt, 0, 4, 1, 0);
        break;
    default:
        break;
    }
}

#define BAD(...) (kire_error_set(err, KIRE_ERR_MODEL, __VA_ARGS__))

static kire_status parse(kire_nn_model *m, kire_error *err)
{
    fb b = {m->file, m->file_size, 0};
    fbt model, sub;
    if (b.n < 8 || memcmp(b.p + 4, "TFL3", 4) != 0)
        return BAD("not a TFLite model (no TFL3 identifier)");
    if (!fb_table(&b, rd32(&b, 0), &model)) return BAD("corrupt model: bad root table");

    fbv codes, subgraphs, buffers;
    fb_vector(&b, &model, 1, 4, &codes);
    fb_vector(&b, &model, 2, 4, &subgraphs);
    fb_vector(&b, &model, 4, 4, &buffers);
    if (b.bad || subgraphs.len < 1) return BAD("corrupt model: no subgraph");
    if (!fb_vec_table(&b, &subgraphs, 0, &sub)) return BAD("corrupt model: bad subgraph");

    int32_t *opcodes = calloc(codes.len + 1, sizeof *opcodes);
    if (!opcodes) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    for (uint32_t i = 0; i < codes.len; i++) {
        fbt oc;
        if (!fb_vec_table(&b, &codes, i, &oc)) break;
        int32_t dep = (int32_t)fb_int(&b, &oc, 0, 1, 1, 0);
        int32_t code = (int32_t)fb_int(&b, &oc, 3, 4, 1, 0);
        opcodes[i] = code > dep ? code : dep; /* schema: max(builtin_code, deprecated_builtin_code) */
    }

    fbv tensors, inputs, outputs, ops;
    fb_vector(&b, &sub, 0, 4, &tensors);
    fb_vector(&b, &sub, 1, 4, &inputs);
    fb_vector(&b, &sub, 2, 4, &outputs);
    fb_vector(&b, &sub, 3, 4, &ops);
    kire_status st = KIRE_OK;
    if (b.bad || tensors.len > 100000 || ops.len > 100000) {
        st = BAD("corrupt model: bad subgraph tables");
        goto done;
    }
    for (uint32_t i = 0; i < tensors.len; i++) {
        fbt t;
        fbv shape;
        if (!fb_vec_table(&b, &tensors, i, &t)) {
            st = BAD("corrupt model: bad tensor %u", i);
            goto done;
        }
        fb_vector(&b, &t, 0, 4, &shape);
        if (b.bad || shape.len > KIRE_NN_MAX_RANK) {
            st = BAD("corrupt model: tensor %u has a bad shape", i);
            goto done;
        }
        int dims[KIRE_NN_MAX_RANK];
        for (uint32_t d = 0; d < shape.len; d++) dims[d] = fb_vec_i32(&b, &shape, d);
        int type = (int)fb_int(&b, &t, 1, 1, 1, 0);
        int id = nn_add_tensor(m, (kire_nn_dtype)type, (int)shape.len, dims);
        if (id < 0) {
            st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
            goto done;
        }
        kire_nn_tensor *kt = &m->tensors[id];
        fb_string(&b, &t, 3, kt->name, sizeof kt->name);
        uint32_t buf = (uint32_t)fb_int(&b, &t, 2, 4, 0, 0);
        if (buf >= buffers.len && buffers.len) {
            st = BAD("corrupt model: tensor %u names buffer %u of %u", i, buf, buffers.len);
            goto done;
        }
        if (buf > 0) {
            fbt bt;
            fbv data;
            if (!fb_vec_table(&b, &buffers, buf, &bt)) {
                st = BAD("corrupt model: bad buffer %u", buf);
                goto done;
            }
            if (fb_vector(&b, &bt, 0, 1, &data) && data.len > 0) {
                kt->raw = b.p + data.data;
                kt->raw_bytes = data.len;
                kt->is_const = 1;
            }
        }
        fbt spt;
        if (fb_sub_table(&b, &t, 6, &spt)) {
            if (!read_sparsity(&b, &spt, &kt->sparsity)) {
                st = BAD("corrupt model: bad sparsity on tensor %u", i);
                goto done;
            }
        }
        if (b.bad) {
            st = BAD("corrupt model: tensor %u", i);
            goto done;
        }
    }
    for (uint32_t i = 0; i < ops.len; i++) {
        fbt o, opt;
        fbv oin, oout;
        if (!fb_vec_table(&b, &ops, i, &o)) {
            st = BAD("corrupt model: bad operator %u", i);
            goto done;
        }
        uint32_t ci = (uint32_t)fb_int(&b, &o, 0, 4, 0, 0);
        fb_vector(&b, &o, 1, 4, &oin);
        fb_vector(&b, &o, 2, 4, &oout);
        if (b.bad || ci >= codes.len || oin.len > KIRE_NN_MAX_IO || oout.len > KIRE_NN_MAX_IO) {
            st = BAD("corrupt model: operator %u has bad operands", i);
            goto done;
        }
        kire_nn_op op;
        memset(&op, 0, sizeof op);
        op.code = (kire_nn_opcode)opcodes[ci];
        op.n_in = (int)oin.len;
        op.n_out = (int)oout.len;
        for (uint32_t k = 0; k < oin.len; k++) op.in[k] = fb_vec_i32(&b, &oin, k);
        for (uint32_t k = 0; k < oout.len; k++) op.out[k] = fb_vec_i32(&b, &oout, k);
        op.stride_h = op.stride_w = op.dilation_h = op.dilation_w = 1;
        if (fb_sub_table(&b, &o, 4, &opt)) read_options(&b, &opt, &op);
        if (b.bad) {
            st = BAD("corrupt model: operator %u options", i);
            goto done;
        }
        if (kire_nn_builder_op(m, &op) < 0) {
            st = kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
            goto done;
        }
    }
    if (inputs.len < 1 || inputs.len > KIRE_NN_MAX_IO || outputs.len < 1 || outputs.len > KIRE_NN_MAX_IO) {
        st = BAD("corrupt model: bad graph inputs/outputs");
        goto done;
    }
    m->n_inputs = (int)inputs.len;
    m->n_outputs = (int)outputs.len;
    for (uint32_t k = 0; k < inputs.len; k++) m->inputs[k] = fb_vec_i32(&b, &inputs, k);
    for (uint32_t k = 0; k < outputs.len; k++) m->outputs[k] = fb_vec_i32(&b, &outputs, k);
    st = nn_finish(m, err);
done:
    free(opcodes);
    return st;
}

kire_status kire_nn_model_from_memory(const void *data, size_t size, kire_nn_model **out, kire_error *err)
{
    *out = NULL;
    if (!data || size < 8 || size > ((size_t)1 << 31))
        return kire_error_set(err, KIRE_ERR_MODEL, "model data is empty or too large");
    kire_nn_model *m = kire_nn_builder_new();
    if (!m || !(m->file = malloc(size))) {
        kire_nn_model_free(m);
        return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory loading model");
    }
    memcpy(m->file, data, size);
    m->file_size = size;
    kire_status st = parse(m, err);
    if (st) {
        kire_nn_model_free(m);
        return st;
    }
    *out = m;
    return KIRE_OK;
}

kire_status kire_nn_model_load(const char *path, kire_nn_model **out, kire_error *err)
{
    *out = NULL;
    FILE *f = fopen(path, "rb");
    if (!f)
        return kire_error_set(err, KIRE_ERR_IO, "cannot open model %s: %s (run 'make setup', or set KIRE_MODEL_DIR to the folder holding the .tflite models)",
                              path, strerror(errno));
    uint8_t *data = NULL;
    size_t size = 0;
    if (fseek(f, 0, SEEK_END) == 0) {
        long len = ftell(f);
        if (len > 0 && fseek(f, 0, SEEK_SET) == 0) {
            data = malloc((size_t)len);
            if (data && fread(data, 1, (size_t)len, f) == (size_t)len) size = (size_t)len;
        }
    }
    fclose(f);
    if (!size) {
        free(data);
        return kire_error_set(err, KIRE_ERR_MODEL, "model %s is empty or unreadable", path);
    }
    kire_status st = kire_nn_model_from_memory(data, size, out, err);
    free(data);
    if (st) kire_error_prefix(err, "model %s", path);
    return st;
}
