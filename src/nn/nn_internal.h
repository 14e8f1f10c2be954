/* nn_internal.h — shared between the nn/ files; not part of the public API. */
#ifndef KIRE_NN_INTERNAL_H
#define KIRE_NN_INTERNAL_H

#include <stdio.h>

#include "kire/nn.h"

int nn_add_tensor(kire_nn_model *m, kire_nn_dtype type, int rank, const int *dims);
kire_status nn_finish(kire_nn_model *m, kire_error *err);

/* Reference kernels (ops_ref.c). buf[i] is the float buffer of tensor i
 * (constants point at their folded data). */
void nn_ref_run_op(const kire_nn_model *m, const kire_nn_op *op, float *const *buf);

/* XNNPACK backend (xnn.c). */
typedef struct nn_xnn nn_xnn;
/* Builds the subgraph over buf (the session's tensor buffers). in_xnn[k]
 * is set to 1 for operators XNNPACK runs; the others are left to the
 * reference kernels, run after the subgraph in model order. */
kire_status nn_xnn_create(const kire_nn_model *m, int threads, float **buf, unsigned char *own, nn_xnn **out,
                          int *in_xnn, kire_error *err);
/* Allocates buf[t] for tensor t if it has none yet (64-byte aligned, zeroed,
 * with slack past the end for vector reads). Returns 0 on out of memory. */
int nn_ensure_buffer(const kire_nn_model *m, int t, float **buf, unsigned char *own);
kire_status nn_xnn_run(nn_xnn *x, kire_error *err);
void nn_xnn_free(nn_xnn *x);
int nn_xnn_available(void);

#endif
