/*
 * kire/nn.h — Kire's neural-network runtime for the TFLite models it ships.
 *
 * Layout: every activation tensor is NHWC float32, batch 1.
 * Filters follow TFLite: CONV_2D [O, KH, KW, I]; DEPTHWISE_CONV_2D
 * [1, KH, KW, I*M]; biases [O].
 *
 * A kire_nn_model is an immutable graph (tensors + operators) read from a
 * .tflite file (kire_nn_model_load) or built in code (kire_nn_builder_*,
 * used by tests). Load-time work — fp16 DEQUANTIZE and sparse DENSIFY of
 * constant weights — is folded into constant float tensors, so the model
 * holds only compute operators afterwards. A kire_nn_session runs a model on
 * one backend: the plain-C reference kernels or XNNPACK.
 */
#ifndef KIRE_NN_H
#define KIRE_NN_H

#include "kire.h"

#include <stddef.h>
#include <stdint.h>

#include "kire/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KIRE_NN_MAX_RANK 6
#define KIRE_NN_MAX_IO 8

/* TFLite TensorType values. */
typedef enum kire_nn_dtype {
    KIRE_NN_F32 = 0,
    KIRE_NN_F16 = 1,
    KIRE_NN_I32 = 2,
    KIRE_NN_U8 = 3,
    KIRE_NN_I64 = 4,
    KIRE_NN_I8 = 9
} kire_nn_dtype;

/* TFLite BuiltinOperator values Kire implements. */
typedef enum kire_nn_opcode {
    KIRE_OP_ADD = 0,
    KIRE_OP_CONCATENATION = 2,
    KIRE_OP_CONV_2D = 3,
    KIRE_OP_DEPTHWISE_CONV_2D = 4,
    KIRE_OP_DEPTH_TO_SPACE = 5,
    KIRE_OP_DEQUANTIZE = 6,
    KIRE_OP_LOGISTIC = 14,
    KIRE_OP_MAX_POOL_2D = 17,
    KIRE_OP_RESHAPE = 22,
    KIRE_OP_RESIZE_BILINEAR = 23,
    KIRE_OP_PAD = 34,
    KIRE_OP_DENSIFY = 124
} kire_nn_opcode;

/* TFLite ActivationFunctionType values. */
typedef enum kire_nn_act {
    KIRE_ACT_NONE = 0,
    KIRE_ACT_RELU = 1,
    KIRE_ACT_RELU_N1_TO_1 = 2,
    KIRE_ACT_RELU6 = 3
} kire_nn_act;

typedef enum kire_nn_padding { KIRE_PAD_SAME = 0, KIRE_PAD_VALID = 1 } kire_nn_padding;

/* Sparse storage of a constant tensor (TFLite SparsityParameters). */
typedef struct kire_nn_sparse_dim {
    int format;              /* 0 dense, 1 CSR */
    int dense_size;          /* for dense levels */
    int n_segments, n_indices;
    int32_t *segments;       /* CSR: n_segments entries */
    int32_t *indices;        /* CSR: n_indices entries */
} kire_nn_sparse_dim;

typedef struct kire_nn_sparsity {
    int n_levels;                       /* traversal order length */
    int traversal_order[2 * KIRE_NN_MAX_RANK];
    int n_block_map;
    int block_map[KIRE_NN_MAX_RANK];
    kire_nn_sparse_dim dims[2 * KIRE_NN_MAX_RANK];
} kire_nn_sparsity;

typedef struct kire_nn_tensor {
    char name[64];
    kire_nn_dtype type;
    int rank;
    int dims[KIRE_NN_MAX_RANK];
    size_t count;                 /* product of dims */
    int is_const;
    const uint8_t *raw;           /* constant bytes as stored (not owned) */
    size_t raw_bytes;
    float *f32;                   /* constant float data (owned), after folding */
    int32_t *i32;                 /* constant int32 data (owned) */
    kire_nn_sparsity *sparsity;   /* owned, NULL if dense */
} kire_nn_tensor;

typedef struct kire_nn_op {
    kire_nn_opcode code;
    int n_in, n_out;
    int in[KIRE_NN_MAX_IO];       /* tensor indices, -1 = absent optional */
    int out[KIRE_NN_MAX_IO];
    kire_nn_act act;
    kire_nn_padding padding;
    int stride_h, stride_w;
    int dilation_h, dilation_w;
    int filter_h, filter_w;       /* pooling window */
    int depth_multiplier;
    int axis;                     /* concatenation */
    int block_size;               /* depth-to-space */
    int align_corners, half_pixel_centers;   /* resize bilinear */
    /* Derived at validation: explicit padding (top, bottom, left, right) for
     * conv/pool, and for PAD the per-axis (before, after) pairs. */
    int pad_top, pad_bottom, pad_left, pad_right;
    int pads[KIRE_NN_MAX_RANK][2];
} kire_nn_op;

typedef struct kire_nn_model {
    uint8_t *file;              /* owned copy of the model bytes (may be NULL) */
    size_t file_size;
    int n_tensors, cap_tensors;
    kire_nn_tensor *tensors;
    int n_ops, cap_ops;
    kire_nn_op *ops;            /* compute operators in execution order */
    int n_inputs, n_outputs;
    int inputs[KIRE_NN_MAX_IO];
    int outputs[KIRE_NN_MAX_IO];
    double flops;               /* multiply-adds x2 per inference (estimate) */
} kire_nn_model;

/* ---- loading ---- */
kire_status kire_nn_model_load(const char *path, kire_nn_model **out, kire_error *err);
/* Parses a TFLite flatbuffer. The bytes are copied. */
kire_status kire_nn_model_from_memory(const void *data, size_t size, kire_nn_model **out,
                                      kire_error *err);
void kire_nn_model_free(kire_nn_model *m);
int kire_nn_model_find_output(const kire_nn_model *m, const char *name);

/* ---- building in code (tests) ---- */
kire_nn_model *kire_nn_builder_new(void);
/* Adds a float tensor; data (if non-NULL) is copied and makes it constant. */
int kire_nn_builder_tensor(kire_nn_model *m, int rank, const int *dims, const float *data);
int kire_nn_builder_tensor_i32(kire_nn_model *m, int rank, const int *dims, const int32_t *data);
/* Adds an operator; returns its index or -1. Fields other than code/in/out
 * are taken from *proto (may be NULL for defaults). */
int kire_nn_builder_op(kire_nn_model *m, const kire_nn_op *proto);
/* Declares graph inputs/outputs, folds constants, validates shapes. */
kire_status kire_nn_builder_finish(kire_nn_model *m, int n_in, const int *in, int n_out,
                                   const int *out, kire_error *err);

typedef struct kire_nn_opts {
    kire_nn_backend backend;
    int threads;           /* at most this many threads; 0 (or more than the CPUs this process may
                              run on) = those CPUs. Each run goes on the pool or on the caller's
                              thread alone, whichever has been faster lately (a busy machine). */
} kire_nn_opts;

typedef struct kire_nn_session kire_nn_session;

kire_status kire_nn_session_create(const kire_nn_model *m, const kire_nn_opts *opts,
                                   kire_nn_session **out, kire_error *err);
void kire_nn_session_free(kire_nn_session *s);
/* Buffers of the graph's i-th input / output (NHWC float32). */
float *kire_nn_input(kire_nn_session *s, int i);
const float *kire_nn_output(const kire_nn_session *s, int i);
kire_status kire_nn_run(kire_nn_session *s, kire_error *err);
kire_nn_backend kire_nn_session_backend(const kire_nn_session *s);
/* Why a KIRE_NN_AUTO session runs the reference kernels (XNNPACK's refusal), or "". */
const char *kire_nn_session_fallback(const kire_nn_session *s);
const char *kire_nn_backend_name(kire_nn_backend b);
/* The CPUs this process may run on (its affinity mask), at least 1. */
int kire_cpus_available(void);

/* IEEE half to float. */
float kire_nn_half_to_float(uint16_t h);

#ifdef __cplusplus
}
#endif
#endif
