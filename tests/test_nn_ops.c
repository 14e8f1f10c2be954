/*
 * test_nn_ops.c — every operator against hand-computed answers (padding,
 * strides, dilation, depth multiplier, bilinear corners, depth-to-space
 * order, fp16 and sparse decoding), and the XNNPACK fast path against the
 * reference kernels on random data.
 */
#include "test_util.h"

#include "kire/nn.h"
#include "../src/nn/nn_internal.h"

/* Runs a one-operator model on the chosen backend; returns malloc'd output. */
static float *run1(kire_nn_model *m, int in, int out, const float *x, kire_nn_backend be)
{
    kire_error err;
    kire_nn_session *s;
    kire_nn_opts o = {be, 1};
    kire_status st = kire_nn_session_create(m, &o, &s, &err);
    if (st) fail_msg("session: %s", err.msg);
    const kire_nn_tensor *ti = &m->tensors[in], *to = &m->tensors[out];
    memcpy(kire_nn_input(s, 0), x, ti->count * sizeof(float));
    assert_int_equal(kire_nn_run(s, &err), KIRE_OK);
    float *y = malloc(to->count * sizeof(float));
    memcpy(y, kire_nn_output(s, 0), to->count * sizeof(float));
    kire_nn_session_free(s);
    return y;
}

static kire_nn_model *finish(kire_nn_model *m, int in, int out)
{
    kire_error err;
    if (kire_nn_builder_finish(m, 1, &in, 1, &out, &err)) fail_msg("finish: %s", err.msg);
    return m;
}

static void test_pad(void **state)
{
    (void)state;
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 1}, NULL);
    int32_t pads[8] = {0, 0, 1, 0, 0, 2, 0, 0};
    int p = kire_nn_builder_tensor_i32(m, 2, (int[]){4, 2}, pads);
    int y = kire_nn_builder_tensor(m, 4, (int[]){1, 3, 4, 1}, NULL);
    kire_nn_op op = {.code = KIRE_OP_PAD, .n_in = 2, .n_out = 1, .in = {x, p}, .out = {y}};
    kire_nn_builder_op(m, &op);
    finish(m, x, y);
    float in[4] = {1, 2, 3, 4};
    const float want[12] = {0, 0, 0, 0, 1, 2, 0, 0, 3, 4, 0, 0};
    for (int be = KIRE_NN_REFERENCE; be <= KIRE_NN_XNNPACK; be++) {
        if (be == KIRE_NN_XNNPACK && !nn_xnn_available()) continue;
        float *out = run1(m, x, y, in, (kire_nn_backend)be);
        for (int i = 0; i < 12; i++) assert_near(out[i], want[i], 0);
        free(out);
    }
    kire_nn_model_free(m);
}

/* 3x3 input 1..9, 2x2 kernel of ones, stride 1, VALID: sums of 2x2 windows. */
static void test_conv_valid_and_same(void **state)
{
    (void)state;
    for (int same = 0; same <= 1; same++) {
        kire_nn_model *m = kire_nn_builder_new();
        int x = kire_nn_builder_tensor(m, 4, (int[]){1, 3, 3, 1}, NULL);
        float w[4] = {1, 1, 1, 1}, b[1] = {0.5f};
        int wt = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 1}, w);
        int bt = kire_nn_builder_tensor(m, 1, (int[]){1}, b);
        int n = same ? 3 : 2;
        int y = kire_nn_builder_tensor(m, 4, (int[]){1, n, n, 1}, NULL);
        kire_nn_op op = {.code = KIRE_OP_CONV_2D, .n_in = 3, .n_out = 1, .in = {x, wt, bt}, .out = {y},
                         .padding = same ? KIRE_PAD_SAME : KIRE_PAD_VALID};
        kire_nn_builder_op(m, &op);
        finish(m, x, y);
        float in[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
        /* SAME with a 2x2 kernel pads 0 before and 1 after (TensorFlow's rule). */
        const float want_valid[4] = {12.5f, 16.5f, 24.5f, 28.5f};
        const float want_same[9] = {12.5f, 16.5f, 9.5f, 24.5f, 28.5f, 15.5f, 15.5f, 17.5f, 9.5f};
        float *out = run1(m, x, y, in, KIRE_NN_REFERENCE);
        for (int i = 0; i < n * n; i++) assert_near(out[i], same ? want_same[i] : want_valid[i], 1e-6);
        free(out);
        kire_nn_model_free(m);
    }
}

static void test_conv_stride_dilation_relu(void **state)
{
    (void)state;
    /* 5x5 input = column index; 3x3 kernel of ones dilated by 2 -> 1x1 window covering columns 0,2,4. */
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, 5, 5, 1}, NULL);
    float w[9];
    for (int i = 0; i < 9; i++) w[i] = 1;
    int wt = kire_nn_builder_tensor(m, 4, (int[]){1, 3, 3, 1}, w);
    int y = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 1}, NULL);
    kire_nn_op op = {.code = KIRE_OP_CONV_2D, .n_in = 3, .n_out = 1, .in = {x, wt, -1}, .out = {y},
                     .padding = KIRE_PAD_VALID, .dilation_h = 2, .dilation_w = 2};
    kire_nn_builder_op(m, &op);
    finish(m, x, y);
    float in[25];
    for (int i = 0; i < 25; i++) in[i] = (float)(i % 5);
    float *out = run1(m, x, y, in, KIRE_NN_REFERENCE);
    assert_near(out[0], 3 * (0 + 2 + 4), 1e-6);
    free(out);
    kire_nn_model_free(m);

    /* Stride 2 SAME on 4x4 -> 2x2; 1x1 kernel of -1 with RELU6: all zero; of +1: picks even pixels. */
    for (int sign = -1; sign <= 1; sign += 2) {
        m = kire_nn_builder_new();
        x = kire_nn_builder_tensor(m, 4, (int[]){1, 4, 4, 1}, NULL);
        float k1[1] = {(float)sign * 2.0f};
        wt = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 1}, k1);
        y = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 1}, NULL);
        kire_nn_op op2 = {.code = KIRE_OP_CONV_2D, .n_in = 3, .n_out = 1, .in = {x, wt, -1}, .out = {y},
                          .padding = KIRE_PAD_SAME, .stride_h = 2, .stride_w = 2, .act = KIRE_ACT_RELU6};
        kire_nn_builder_op(m, &op2);
        finish(m, x, y);
        float in16[16];
        for (int i = 0; i < 16; i++) in16[i] = (float)i;
        out = run1(m, x, y, in16, KIRE_NN_REFERENCE);
        const float want[4] = {0, 4, 6, 6}; /* 2*{0,2,8,10} clamped to 6 */
        for (int i = 0; i < 4; i++) assert_near(out[i], sign > 0 ? want[i] : 0, 1e-6);
        free(out);
        kire_nn_model_free(m);
    }
}

static void test_depthwise_multiplier(void **state)
{
    (void)state;
    /* 2 channels, multiplier 2: output channel oc reads input channel oc/2. */
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 2}, NULL);
    float w[4] = {1, 10, 100, 1000};
    float b[4] = {0, 0, 0, 1};
    int wt = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 4}, w);
    int bt = kire_nn_builder_tensor(m, 1, (int[]){4}, b);
    int y = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 4}, NULL);
    kire_nn_op op = {.code = KIRE_OP_DEPTHWISE_CONV_2D, .n_in = 3, .n_out = 1, .in = {x, wt, bt}, .out = {y},
                     .padding = KIRE_PAD_VALID, .depth_multiplier = 2};
    kire_nn_builder_op(m, &op);
    finish(m, x, y);
    float in[2] = {2, 3};
    const float want[4] = {2, 20, 300, 3001};
    for (int be = KIRE_NN_REFERENCE; be <= KIRE_NN_XNNPACK; be++) {
        if (be == KIRE_NN_XNNPACK && !nn_xnn_available()) continue;
        float *out = run1(m, x, y, in, (kire_nn_backend)be);
        for (int i = 0; i < 4; i++) assert_near(out[i], want[i], 1e-4);
        free(out);
    }
    kire_nn_model_free(m);
}

static float *resize(int H, int W, int OH, int OW, int align, int half, const float *in, kire_nn_backend be)
{
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, H, W, 1}, NULL);
    int32_t sz[2] = {OH, OW};
    int s = kire_nn_builder_tensor_i32(m, 1, (int[]){2}, sz);
    int y = kire_nn_builder_tensor(m, 4, (int[]){1, OH, OW, 1}, NULL);
    kire_nn_op op = {.code = KIRE_OP_RESIZE_BILINEAR, .n_in = 2, .n_out = 1, .in = {x, s}, .out = {y},
                     .align_corners = align, .half_pixel_centers = half};
    kire_nn_builder_op(m, &op);
    finish(m, x, y);
    float *out = run1(m, x, y, in, be);
    kire_nn_model_free(m);
    return out;
}

static void test_resize_bilinear_corners(void **state)
{
    (void)state;
    const float in[4] = {0, 1, 2, 3}; /* 2x2: [[0,1],[2,3]] */
    for (int be = KIRE_NN_REFERENCE; be <= KIRE_NN_XNNPACK; be++) {
        if (be == KIRE_NN_XNNPACK && !nn_xnn_available()) continue;
        /* align_corners: corners of the 3x3 output equal the input corners, centre is the mean. */
        float *o = resize(2, 2, 3, 3, 1, 0, in, (kire_nn_backend)be);
        assert_near(o[0], 0, 1e-6);
        assert_near(o[2], 1, 1e-6);
        assert_near(o[6], 2, 1e-6);
        assert_near(o[8], 3, 1e-6);
        assert_near(o[4], 1.5, 1e-6);
        free(o);
        /* half-pixel centres, 2x upsampling of a row [0, 1] -> [0, 0.25, 0.75, 1]. */
        o = resize(2, 2, 4, 4, 0, 1, in, (kire_nn_backend)be);
        const float row[4] = {0, 0.25f, 0.75f, 1};
        for (int i = 0; i < 4; i++) assert_near(o[i], row[i], 1e-6);
        assert_near(o[15], 3, 1e-6);
        free(o);
        /* legacy (neither flag): src = dst * in/out -> [0, 0.5, 1, 1]. */
        o = resize(2, 2, 4, 4, 0, 0, in, (kire_nn_backend)be);
        const float leg[4] = {0, 0.5f, 1, 1};
        for (int i = 0; i < 4; i++) assert_near(o[i], leg[i], 1e-6);
        free(o);
    }
}

static void test_depth_to_space_order(void **state)
{
    (void)state;
    /* One pixel with 8 channels, block 2 -> 2x2 pixels of 2 channels, DCR order:
     * out[by][bx][c] = in[(by*2 + bx)*2 + c]. */
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 8}, NULL);
    int y = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 2}, NULL);
    kire_nn_op op = {.code = KIRE_OP_DEPTH_TO_SPACE, .n_in = 1, .n_out = 1, .in = {x}, .out = {y}, .block_size = 2};
    kire_nn_builder_op(m, &op);
    finish(m, x, y);
    float in[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    for (int be = KIRE_NN_REFERENCE; be <= KIRE_NN_XNNPACK; be++) {
        if (be == KIRE_NN_XNNPACK && !nn_xnn_available()) continue;
        float *o = run1(m, x, y, in, (kire_nn_backend)be);
        for (int i = 0; i < 8; i++) assert_near(o[i], i, 0);
        free(o);
    }
    kire_nn_model_free(m);
    /* 1x2 pixels of 4 channels, block 2: second pixel's channels land in columns 2,3. */
    m = kire_nn_builder_new();
    x = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 2, 4}, NULL);
    y = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 4, 1}, NULL);
    kire_nn_op op2 = {.code = KIRE_OP_DEPTH_TO_SPACE, .n_in = 1, .n_out = 1, .in = {x}, .out = {y}, .block_size = 2};
    kire_nn_builder_op(m, &op2);
    finish(m, x, y);
    float in2[8] = {0, 1, 2, 3, 10, 11, 12, 13};
    const float want[8] = {0, 1, 10, 11, 2, 3, 12, 13};
    float *o = run1(m, x, y, in2, KIRE_NN_REFERENCE);
    for (int i = 0; i < 8; i++) assert_near(o[i], want[i], 0);
    free(o);
    kire_nn_model_free(m);
}

static void test_max_pool_add_concat_logistic(void **state)
{
    (void)state;
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 1}, NULL);
    int p = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 1}, NULL);
    float c1[1] = {-4};
    int k = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 1}, c1);
    int a = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 1}, NULL);
    int s = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 1}, NULL);
    int y = kire_nn_builder_tensor(m, 4, (int[]){1, 1, 1, 2}, NULL);
    kire_nn_op pool = {.code = KIRE_OP_MAX_POOL_2D, .n_in = 1, .n_out = 1, .in = {x}, .out = {p},
                       .padding = KIRE_PAD_VALID, .filter_h = 2, .filter_w = 2, .stride_h = 2, .stride_w = 2};
    kire_nn_op add = {.code = KIRE_OP_ADD, .n_in = 2, .n_out = 1, .in = {p, k}, .out = {a}};
    kire_nn_op sig = {.code = KIRE_OP_LOGISTIC, .n_in = 1, .n_out = 1, .in = {a}, .out = {s}};
    kire_nn_op cat = {.code = KIRE_OP_CONCATENATION, .n_in = 2, .n_out = 1, .in = {a, s}, .out = {y}, .axis = -1};
    kire_nn_builder_op(m, &pool);
    kire_nn_builder_op(m, &add);
    kire_nn_builder_op(m, &sig);
    kire_nn_builder_op(m, &cat);
    finish(m, x, y);
    float in[4] = {1, 7, 3, 4};
    for (int be = KIRE_NN_REFERENCE; be <= KIRE_NN_XNNPACK; be++) {
        if (be == KIRE_NN_XNNPACK && !nn_xnn_available()) continue;
        float *o = run1(m, x, y, in, (kire_nn_backend)be);
        assert_near(o[0], 3, 1e-6);                          /* max 7, minus 4 */
        assert_near(o[1], 1.0 / (1.0 + exp(-3.0)), 1e-6);   /* sigmoid(3) */
        free(o);
    }
    kire_nn_model_free(m);
}

static void test_fp16_decoding(void **state)
{
    (void)state;
    assert_near(kire_nn_half_to_float(0x3C00), 1.0, 0);
    assert_near(kire_nn_half_to_float(0xC000), -2.0, 0);
    assert_near(kire_nn_half_to_float(0x3555), 0.333251953125, 0);
    assert_near(kire_nn_half_to_float(0x7BFF), 65504.0, 0);
    assert_near(kire_nn_half_to_float(0x0001), 5.960464477539063e-08, 1e-20); /* smallest subnormal */
    assert_near(kire_nn_half_to_float(0x03FF), 6.097555160522461e-05, 1e-15); /* largest subnormal */
    assert_true(isinf(kire_nn_half_to_float(0x7C00)));
    assert_true(signbit(kire_nn_half_to_float(0x8000)));
}

/* Builds a DEQUANTIZE(DENSIFY(sparse fp16)) weight like the detector's and checks the dense values. */
static void test_sparse_densify(void **state)
{
    (void)state;
    kire_nn_model *m = kire_nn_builder_new();
    /* Dense 2x3 matrix [[0, 1.5, 0], [-2, 0, 4]] in CSR: row dim dense, column dim sparse. */
    static const uint16_t vals[3] = {0x3E00, 0xC000, 0x4400}; /* 1.5, -2, 4 */
    int sp = nn_add_tensor(m, KIRE_NN_F16, 2, (int[]){2, 3});
    kire_nn_tensor *t = &m->tensors[sp];
    t->raw = (const uint8_t *)vals;
    t->raw_bytes = sizeof vals;
    t->is_const = 1;
    t->sparsity = calloc(1, sizeof *t->sparsity);
    t->sparsity->n_levels = 2;
    t->sparsity->traversal_order[0] = 0;
    t->sparsity->traversal_order[1] = 1;
    t->sparsity->dims[0].format = 0;
    t->sparsity->dims[0].dense_size = 2;
    t->sparsity->dims[1].format = 1;
    t->sparsity->dims[1].n_segments = 3;
    t->sparsity->dims[1].segments = malloc(3 * sizeof(int32_t));
    t->sparsity->dims[1].n_indices = 3;
    t->sparsity->dims[1].indices = malloc(3 * sizeof(int32_t));
    memcpy(t->sparsity->dims[1].segments, (int32_t[]){0, 1, 3}, 3 * sizeof(int32_t));
    memcpy(t->sparsity->dims[1].indices, (int32_t[]){1, 0, 2}, 3 * sizeof(int32_t));
    int dense16 = nn_add_tensor(m, KIRE_NN_F16, 2, (int[]){2, 3});
    int dense = kire_nn_builder_tensor(m, 2, (int[]){2, 3}, NULL);
    kire_nn_op d1 = {.code = KIRE_OP_DENSIFY, .n_in = 1, .n_out = 1, .in = {sp}, .out = {dense16}};
    kire_nn_op d2 = {.code = KIRE_OP_DEQUANTIZE, .n_in = 1, .n_out = 1, .in = {dense16}, .out = {dense}};
    kire_nn_builder_op(m, &d1);
    kire_nn_builder_op(m, &d2);
    /* A graph using it: y = x + W. */
    int x = kire_nn_builder_tensor(m, 2, (int[]){2, 3}, NULL);
    int y = kire_nn_builder_tensor(m, 2, (int[]){2, 3}, NULL);
    kire_nn_op add = {.code = KIRE_OP_ADD, .n_in = 2, .n_out = 1, .in = {x, dense}, .out = {y}};
    kire_nn_builder_op(m, &add);
    finish(m, x, y);
    assert_int_equal(m->n_ops, 1); /* load-time operators folded away */
    const float want[6] = {0, 1.5f, 0, -2, 0, 4};
    for (int i = 0; i < 6; i++) assert_near(m->tensors[dense].f32[i], want[i], 0);
    float zero[6] = {0};
    float *o = run1(m, x, y, zero, KIRE_NN_REFERENCE);
    for (int i = 0; i < 6; i++) assert_near(o[i], want[i], 0);
    free(o);
    kire_nn_model_free(m);

    /* An index outside the dense shape is a model error, not a crash. */
    m = kire_nn_builder_new();
    sp = nn_add_tensor(m, KIRE_NN_F16, 2, (int[]){2, 3});
    t = &m->tensors[sp];
    t->raw = (const uint8_t *)vals;
    t->raw_bytes = sizeof vals;
    t->is_const = 1;
    t->sparsity = calloc(1, sizeof *t->sparsity);
    t->sparsity->n_levels = 2;
    t->sparsity->traversal_order[1] = 1;
    t->sparsity->dims[0].dense_size = 2;
    t->sparsity->dims[1].format = 1;
    t->sparsity->dims[1].n_segments = 3;
    t->sparsity->dims[1].segments = malloc(3 * sizeof(int32_t));
    t->sparsity->dims[1].n_indices = 3;
    t->sparsity->dims[1].indices = malloc(3 * sizeof(int32_t));
    memcpy(t->sparsity->dims[1].segments, (int32_t[]){0, 1, 3}, 3 * sizeof(int32_t));
    memcpy(t->sparsity->dims[1].indices, (int32_t[]){1, 0, 7}, 3 * sizeof(int32_t));
    dense = kire_nn_builder_tensor(m, 2, (int[]){2, 3}, NULL);
    kire_nn_op d3 = {.code = KIRE_OP_DENSIFY, .n_in = 1, .n_out = 1, .in = {sp}, .out = {dense}};
    kire_nn_builder_op(m, &d3);
    x = kire_nn_builder_tensor(m, 2, (int[]){2, 3}, NULL);
    y = kire_nn_builder_tensor(m, 2, (int[]){2, 3}, NULL);
    kire_nn_builder_op(m, &add);
    m->ops[1].in[0] = x;
    m->ops[1].in[1] = dense;
    m->ops[1].out[0] = y;
    kire_error err;
    int in_ids[1] = {x}, out_ids[1] = {y};
    assert_int_equal(kire_nn_builder_finish(m, 1, in_ids, 1, out_ids, &err), KIRE_ERR_MODEL);
    kire_nn_model_free(m);
}

/* Random data through each operator kind: XNNPACK equals the reference within 1e-4. */
static void fill(float *v, size_t n, unsigned *seed)
{
    for (size_t i = 0; i < n; i++) {
        *seed = *seed * 1103515245u + 12345u;
        v[i] = ((*seed >> 8) & 0xffff) / 32768.0f - 1.0f;
    }
}

static void compare_backends(kire_nn_model *m, int x, int y, unsigned seed)
{
    size_t n = m->tensors[x].count;
    float *in = malloc(n * sizeof(float));
    fill(in, n, &seed);
    float *a = run1(m, x, y, in, KIRE_NN_REFERENCE);
    float *b = run1(m, x, y, in, KIRE_NN_XNNPACK);
    for (size_t i = 0; i < m->tensors[y].count; i++)
        if (fabsf(a[i] - b[i]) > 1e-4f * fmaxf(1.0f, fabsf(a[i]))) fail_msg("element %zu: ref %g xnn %g", i, a[i], b[i]);
    free(in);
    free(a);
    free(b);
}

static void test_fast_equals_reference(void **state)
{
    (void)state;
    if (!nn_xnn_available()) skip();
    unsigned seed = 7;
    struct { int code, k, stride, dil, pad, act, cin, cout; } cases[] = {
        {KIRE_OP_CONV_2D, 3, 1, 1, KIRE_PAD_SAME, KIRE_ACT_RELU, 8, 16},
        {KIRE_OP_CONV_2D, 3, 2, 1, KIRE_PAD_SAME, KIRE_ACT_NONE, 3, 24},
        {KIRE_OP_CONV_2D, 1, 1, 1, KIRE_PAD_VALID, KIRE_ACT_RELU6, 32, 8},
        {KIRE_OP_CONV_2D, 3, 1, 2, KIRE_PAD_VALID, KIRE_ACT_NONE, 4, 4},
        {KIRE_OP_DEPTHWISE_CONV_2D, 5, 1, 1, KIRE_PAD_SAME, KIRE_ACT_NONE, 16, 16},
        {KIRE_OP_DEPTHWISE_CONV_2D, 3, 2, 1, KIRE_PAD_SAME, KIRE_ACT_RELU, 16, 16},
        {KIRE_OP_DEPTHWISE_CONV_2D, 3, 1, 2, KIRE_PAD_SAME, KIRE_ACT_NONE, 8, 16},
        {KIRE_OP_MAX_POOL_2D, 2, 2, 1, KIRE_PAD_VALID, KIRE_ACT_NONE, 8, 8},
        {KIRE_OP_MAX_POOL_2D, 3, 2, 1, KIRE_PAD_SAME, KIRE_ACT_NONE, 8, 8},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const int H = 13, W = 11;
        kire_nn_model *m = kire_nn_builder_new();
        int x = kire_nn_builder_tensor(m, 4, (int[]){1, H, W, cases[c].cin}, NULL);
        int k = cases[c].k, s = cases[c].stride, d = cases[c].dil, eff = (k - 1) * d + 1;
        int oh = cases[c].pad == KIRE_PAD_SAME ? (H + s - 1) / s : (H - eff) / s + 1;
        int ow = cases[c].pad == KIRE_PAD_SAME ? (W + s - 1) / s : (W - eff) / s + 1;
        int y = kire_nn_builder_tensor(m, 4, (int[]){1, oh, ow, cases[c].cout}, NULL);
        kire_nn_op op = {.code = (kire_nn_opcode)cases[c].code, .n_out = 1, .in = {x}, .out = {y},
                         .padding = (kire_nn_padding)cases[c].pad, .stride_h = s, .stride_w = s, .dilation_h = d,
                         .dilation_w = d, .act = (kire_nn_act)cases[c].act};
        if (cases[c].code == KIRE_OP_MAX_POOL_2D) {
            op.n_in = 1;
            op.filter_h = op.filter_w = k;
            op.dilation_h = op.dilation_w = 1;
        } else {
            int dw = cases[c].code == KIRE_OP_DEPTHWISE_CONV_2D;
            size_t nw = (size_t)(dw ? 1 : cases[c].cout) * k * k * (dw ? cases[c].cout : cases[c].cin);
            float *w = malloc(nw * sizeof(float)), *b = malloc((size_t)cases[c].cout * sizeof(float));
            fill(w, nw, &seed);
            fill(b, (size_t)cases[c].cout, &seed);
            int wt = kire_nn_builder_tensor(m, 4, (int[]){dw ? 1 : cases[c].cout, k, k, dw ? cases[c].cout : cases[c].cin}, w);
            int bt = kire_nn_builder_tensor(m, 1, (int[]){cases[c].cout}, b);
            free(w);
            free(b);
            op.n_in = 3;
            op.in[1] = wt;
            op.in[2] = bt;
        }
        kire_nn_builder_op(m, &op);
        finish(m, x, y);
        compare_backends(m, x, y, seed + (unsigned)c);
        kire_nn_model_free(m);
    }
    /* Broadcast add, pad, resize, depth-to-space, reshape and logistic chained. */
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, 6, 5, 8}, NULL);
    float bias[8];
    fill(bias, 8, &seed);
    int b = kire_nn_builder_tensor(m, 1, (int[]){8}, bias);
    int a = kire_nn_builder_tensor(m, 4, (int[]){1, 6, 5, 8}, NULL);
    int32_t pads[8] = {0, 0, 1, 1, 2, 0, 0, 0};
    int pt = kire_nn_builder_tensor_i32(m, 2, (int[]){4, 2}, pads);
    int p = kire_nn_builder_tensor(m, 4, (int[]){1, 8, 7, 8}, NULL);
    int32_t sz[2] = {16, 14};
    int st = kire_nn_builder_tensor_i32(m, 1, (int[]){2}, sz);
    int r = kire_nn_builder_tensor(m, 4, (int[]){1, 16, 14, 8}, NULL);
    int d2s = kire_nn_builder_tensor(m, 4, (int[]){1, 32, 28, 2}, NULL);
    int rs = kire_nn_builder_tensor(m, 2, (int[]){1, 32 * 28 * 2}, NULL);
    int y = kire_nn_builder_tensor(m, 2, (int[]){1, 32 * 28 * 2}, NULL);
    kire_nn_op ops[] = {
        {.code = KIRE_OP_ADD, .n_in = 2, .n_out = 1, .in = {x, b}, .out = {a}, .act = KIRE_ACT_RELU_N1_TO_1},
        {.code = KIRE_OP_PAD, .n_in = 2, .n_out = 1, .in = {a, pt}, .out = {p}},
        {.code = KIRE_OP_RESIZE_BILINEAR, .n_in = 2, .n_out = 1, .in = {p, st}, .out = {r}, .half_pixel_centers = 1},
        {.code = KIRE_OP_DEPTH_TO_SPACE, .n_in = 1, .n_out = 1, .in = {r}, .out = {d2s}, .block_size = 2},
        {.code = KIRE_OP_RESHAPE, .n_in = 1, .n_out = 1, .in = {d2s}, .out = {rs}},
        {.code = KIRE_OP_LOGISTIC, .n_in = 1, .n_out = 1, .in = {rs}, .out = {y}},
    };
    for (size_t i = 0; i < sizeof ops / sizeof ops[0]; i++) kire_nn_builder_op(m, &ops[i]);
    finish(m, x, y);
    compare_backends(m, x, y, 99);
    kire_nn_model_free(m);
}

static void test_validation_rejects_bad_shapes(void **state)
{
    (void)state;
    kire_error err;
    kire_nn_model *m = kire_nn_builder_new();
    int x = kire_nn_builder_tensor(m, 4, (int[]){1, 4, 4, 3}, NULL);
    float w[2 * 3 * 3 * 4] = {0};
    int wt = kire_nn_builder_tensor(m, 4, (int[]){2, 3, 3, 4}, w); /* 4 input channels, tensor has 3 */
    int y = kire_nn_builder_tensor(m, 4, (int[]){1, 4, 4, 2}, NULL);
    kire_nn_op op = {.code = KIRE_OP_CONV_2D, .n_in = 2, .n_out = 1, .in = {x, wt}, .out = {y}};
    kire_nn_builder_op(m, &op);
    assert_int_equal(kire_nn_builder_finish(m, 1, &x, 1, &y, &err), KIRE_ERR_MODEL);
    assert_non_null(strstr(err.msg, "conv"));
    kire_nn_model_free(m);
    /* A tensor read before it is written. */
    m = kire_nn_builder_new();
    x = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 1}, NULL);
    int t = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 1}, NULL);
    y = kire_nn_builder_tensor(m, 4, (int[]){1, 2, 2, 1}, NULL);
    kire_nn_op lg = {.code = KIRE_OP_LOGISTIC, .n_in = 1, .n_out = 1, .in = {t}, .out = {y}};
    kire_nn_builder_op(m, &lg);
    assert_int_equal(kire_nn_builder_finish(m, 1, &x, 1, &y, &err), KIRE_ERR_MODEL);
    kire_nn_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pad),
        cmocka_unit_test(test_conv_valid_and_same),
        cmocka_unit_test(test_conv_stride_dilation_relu),
        cmocka_unit_test(test_depthwise_multiplier),
        cmocka_unit_test(test_resize_bilinear_corners),
        cmocka_unit_test(test_depth_to_space_order),
        cmocka_unit_test(test_max_pool_add_concat_logistic),
        cmocka_unit_test(test_fp16_decoding),
        cmocka_unit_test(test_sparse_densify),
        cmocka_unit_test(test_fast_equals_reference),
        cmocka_unit_test(test_validation_rejects_bad_shapes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
