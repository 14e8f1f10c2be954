/*
 * test_tflite.c — the TFLite reader on the real BlazePose models (operator
 * inventory, shapes), corrupt and truncated model files (an error, never a
 * crash), and the fast path against the reference on whole models.
 */
#include "test_util.h"

#include "kire/nn.h"
#include "../src/nn/nn_internal.h"

static uint8_t *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *b = malloc((size_t)len);
    *n = fread(b, 1, (size_t)len, f);
    fclose(f);
    return b;
}

static void count_ops(const kire_nn_model *m, int *counts)
{
    memset(counts, 0, 128 * sizeof(int));
    for (int k = 0; k < m->n_ops; k++) counts[m->ops[k].code & 127]++;
}

static void test_detector_inventory(void **state)
{
    (void)state;
    kire_nn_model *m;
    kire_error err;
    if (kire_nn_model_load(model_path("pose_detection.tflite"), &m, &err)) fail_msg("%s", err.msg);
    int c[128];
    count_ops(m, c);
    /* runtime-notes: after folding DEQUANTIZE (144) and DENSIFY (38) into constants. */
    assert_int_equal(c[KIRE_OP_CONV_2D], 45);
    assert_int_equal(c[KIRE_OP_DEPTHWISE_CONV_2D], 28);
    assert_int_equal(c[KIRE_OP_ADD], 15);
    assert_int_equal(c[KIRE_OP_PAD], 8);
    assert_int_equal(c[KIRE_OP_RESHAPE], 6);
    assert_int_equal(c[KIRE_OP_DEPTH_TO_SPACE], 3);
    assert_int_equal(c[KIRE_OP_RESIZE_BILINEAR], 2);
    assert_int_equal(c[KIRE_OP_CONCATENATION], 2);
    assert_int_equal(m->n_ops, 109);
    const kire_nn_tensor *in = &m->tensors[m->inputs[0]];
    assert_string_equal(in->name, "input_1");
    assert_int_equal(in->dims[1], 224);
    assert_int_equal(in->dims[3], 3);
    assert_int_equal(m->n_outputs, 2);
    assert_int_equal(m->tensors[m->outputs[0]].count, 2254 * 12);
    assert_int_equal(m->tensors[m->outputs[1]].count, 2254);
    kire_nn_model_free(m);
}

static void test_landmark_inventory(void **state)
{
    (void)state;
    static const struct { const char *file; int conv, dw, add, pool; } want[] = {
        {"pose_landmark_lite.tflite", 54, 34, 25, 2},
        {"pose_landmark_full.tflite", 58, 38, 28, 2},
        {"pose_landmark_heavy.tflite", 116, 82, 73, 5},
    };
    for (int i = 0; i < 3; i++) {
        kire_nn_model *m;
        kire_error err;
        if (kire_nn_model_load(model_path(want[i].file), &m, &err)) fail_msg("%s", err.msg);
        int c[128];
        count_ops(m, c);
        assert_int_equal(c[KIRE_OP_CONV_2D], want[i].conv);
        assert_int_equal(c[KIRE_OP_DEPTHWISE_CONV_2D], want[i].dw);
        assert_int_equal(c[KIRE_OP_ADD], want[i].add);
        assert_int_equal(c[KIRE_OP_MAX_POOL_2D], want[i].pool);
        assert_int_equal(c[KIRE_OP_LOGISTIC], 1);
        assert_int_equal(m->n_outputs, 5);
        assert_int_equal(kire_nn_model_find_output(m, "Identity_3") >= 0, 1);
        assert_int_equal(m->tensors[m->outputs[kire_nn_model_find_output(m, "Identity")]].count, 195);
        kire_nn_model_free(m);
    }
}

static void test_corrupt_models_give_errors(void **state)
{
    (void)state;
    size_t n = 0;
    uint8_t *orig = slurp(model_path("pose_detection.tflite"), &n);
    assert_non_null(orig);
    uint8_t *buf = malloc(n);
    kire_nn_model *m;
    kire_error err;
    int loaded = 0, refused = 0;
    /* Truncations at many lengths. */
    for (int i = 0; i < 120; i++) {
        size_t len = (size_t)((double)n * i / 120.0);
        kire_status st = kire_nn_model_from_memory(orig, len, &m, &err);
        if (st == KIRE_OK) {
            loaded++;
            kire_nn_model_free(m);
        } else {
            assert_int_equal(st == KIRE_ERR_MODEL || st == KIRE_ERR_UNSUPPORTED, 1);
            refused++;
        }
    }
    assert_true(refused >= 119); /* only the whole file loads */
    /* Random byte corruption in the flatbuffer structure (the first and last 64 KiB
     * hold tables and vectors; the middle is mostly weights). */
    unsigned seed = 12345;
    for (int i = 0; i < 300; i++) {
        memcpy(buf, orig, n);
        for (int k = 0; k < 4; k++) {
            seed = seed * 1664525u + 1013904223u;
            size_t at = (seed >> 4) % 65536;
            if (i & 1) at = n - 1 - at;
            buf[at] ^= (uint8_t)(1u << (seed & 7));
        }
        kire_status st = kire_nn_model_from_memory(buf, n, &m, &err);
        if (st == KIRE_OK) {
            loaded++;
            /* A model that still validates must also run without faults. */
            kire_nn_session *s;
            kire_nn_opts o = {KIRE_NN_XNNPACK, 1};
            if (kire_nn_session_create(m, &o, &s, &err) == KIRE_OK) {
                kire_nn_run(s, &err);
                kire_nn_session_free(s);
            }
            kire_nn_model_free(m);
        } else {
            assert_true(strlen(err.msg) > 0);
        }
    }
    /* Not a model at all. */
    const char *text = "this is not a tflite model, just some text";
    assert_int_equal(kire_nn_model_from_memory(text, strlen(text), &m, &err), KIRE_ERR_MODEL);
    assert_int_equal(kire_nn_model_load("/nonexistent/model.tflite", &m, &err), KIRE_ERR_IO);
    free(buf);
    free(orig);
}

/* A smooth synthetic image (gradients and discs) as a model input in [lo, hi]. */
static void synthetic_input(float *x, int n, float lo, float hi)
{
    for (int r = 0; r < n; r++)
        for (int c = 0; c < n; c++)
            for (int ch = 0; ch < 3; ch++) {
                float dx = c - n * 0.5f, dy = r - n * 0.4f;
                float v = 0.5f + 0.3f * sinf(c * 0.05f + ch) * cosf(r * 0.04f);
                if (dx * dx + dy * dy < (n * 0.15f) * (n * 0.15f)) v = 0.9f - 0.2f * ch;
                x[((size_t)r * n + c) * 3 + ch] = lo + (hi - lo) * v;
            }
}

static void whole_model(const char *file, int n, float lo, float hi)
{
    kire_nn_model *m;
    kire_error err;
    if (kire_nn_model_load(model_path(file), &m, &err)) fail_msg("%s", err.msg);
    kire_nn_session *ref, *fast;
    kire_nn_opts o1 = {KIRE_NN_REFERENCE, 1}, o2 = {KIRE_NN_XNNPACK, 2};
    assert_int_equal(kire_nn_session_create(m, &o1, &ref, &err), KIRE_OK);
    if (kire_nn_session_create(m, &o2, &fast, &err)) fail_msg("%s", err.msg);
    assert_int_equal(kire_nn_session_backend(fast), KIRE_NN_XNNPACK);
    synthetic_input(kire_nn_input(ref, 0), n, lo, hi);
    memcpy(kire_nn_input(fast, 0), kire_nn_input(ref, 0), (size_t)n * n * 3 * sizeof(float));
    assert_int_equal(kire_nn_run(ref, &err), KIRE_OK);
    assert_int_equal(kire_nn_run(fast, &err), KIRE_OK);
    /* Compare the outputs in the units the pipeline reads them in: landmark and box
     * coordinates divided by the crop size, logits through the sigmoid (raw logits
     * reach +-1000 in the segmentation head, where float summation order alone
     * moves them by 1e-4 relative). */
    for (int i = 0; i < m->n_outputs; i++) {
        const kire_nn_tensor *t = &m->tensors[m->outputs[i]];
        const float *a = kire_nn_output(ref, i), *b = kire_nn_output(fast, i);
        double worst = 0;
        for (size_t j = 0; j < t->count; j++) {
            double va = a[j], vb = b[j];
            if (!strcmp(t->name, "Identity") && t->count == 195) {
                if (j % 5 < 3) { va /= 256; vb /= 256; }
                else { va = 1 / (1 + exp(-va)); vb = 1 / (1 + exp(-vb)); }
            } else if (!strcmp(t->name, "Identity_2") || !strcmp(t->name, "Identity_3") ||
                       (n == 224 && !strcmp(t->name, "Identity_1"))) {
                va = 1 / (1 + exp(-va));
                vb = 1 / (1 + exp(-vb));
            } else if (n == 224) {
                va /= 224;
                vb /= 224;
            }
            worst = fmax(worst, fabs(va - vb));
        }
        /* The segmentation head's logits reach +-1000; summation order alone moves
         * them by ~1e-4 relative, so its probabilities get 2e-3 (measured: 1e-3). */
        double tol = !strcmp(t->name, "Identity_2") ? 2e-3 : 1e-4;
        if (worst > tol) fail_msg("%s output %s: max difference %g > %g", file, t->name, worst, tol);
    }
    kire_nn_session_free(ref);
    kire_nn_session_free(fast);
    kire_nn_model_free(m);
}

static void test_whole_models_fast_equals_reference(void **state)
{
    (void)state;
    if (!nn_xnn_available()) skip();
    whole_model("pose_detection.tflite", 224, -1, 1);
    whole_model("pose_landmark_lite.tflite", 256, 0, 1);
    whole_model("pose_landmark_full.tflite", 256, 0, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_detector_inventory),
        cmocka_unit_test(test_landmark_inventory),
        cmocka_unit_test(test_corrupt_models_give_errors),
        cmocka_unit_test(test_whole_models_fast_equals_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
