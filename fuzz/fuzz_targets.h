/*
 * fuzz_targets.h — the entry points fuzzed by libFuzzer (scripts/fuzz.sh)
 * and replayed on every saved input by the regression test
 * (tests/test_fuzz_regress.c). Each takes arbitrary bytes and must return
 * without crashing, hanging or leaking, whatever they are.
 */
#ifndef KIRE_FUZZ_TARGETS_H
#define KIRE_FUZZ_TARGETS_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "kire/bvh.h"
#include "kire/json.h"
#include "kire/mmd.h"
#include "kire/nn.h"

static inline int fuzz_bvh(const uint8_t *data, size_t size)
{
    kire_motion m;
    kire_error err;
    if (kire_bvh_parse((const char *)data, size, "fuzz.bvh", NULL, &m, &err) == KIRE_OK) {
        /* A motion that parses must also survive forward kinematics and writing. */
        if (m.n_frames > 0 && (size_t)m.n_frames * m.skel.n_joints < 100000) {
            float *wp = malloc((size_t)m.n_frames * m.skel.n_joints * 3 * sizeof(float));
            if (wp) kire_motion_fk(&m, wp, NULL);
            free(wp);
            FILE *f = fopen("/dev/null", "w");
            if (f) {
                kire_bvh_write_stream(f, &m, 0.01, &err);
                fclose(f);
            }
        }
        kire_motion_free(&m);
    }
    return 0;
}

static inline int fuzz_tflite(const uint8_t *data, size_t size)
{
    kire_nn_model *m;
    kire_error err;
    if (kire_nn_model_from_memory(data, size, &m, &err) == KIRE_OK) {
        kire_nn_session *s;
        kire_nn_opts o = {KIRE_NN_REFERENCE, 1};
        /* Run only small graphs: the fuzzer looks for parser bugs, not slow models. */
        if (m->flops < 2e6 && kire_nn_session_create(m, &o, &s, &err) == KIRE_OK) {
            kire_nn_run(s, &err);
            kire_nn_session_free(s);
        }
        kire_nn_model_free(m);
    }
    return 0;
}

static inline int fuzz_json(const uint8_t *data, size_t size)
{
    kire_json *j;
    kire_error err;
    if (kire_json_parse((const char *)data, size, &j, &err) == KIRE_OK) {
        /* Walk it as the landmark reader does. */
        const kire_json *fr = kire_json_get(j, "frames");
        for (size_t i = 0; fr && i < fr->n; i++) (void)kire_json_num(kire_json_get(&fr->child[i], "time"), 0);
        kire_json_free(j);
    }
    return 0;
}

/* VMD: a file that parses must also write back and pose the standard model. */
static inline int fuzz_vmd(const uint8_t *data, size_t size)
{
    kire_vmd v;
    kire_error err;
    if (kire_vmd_parse(data, size, "fuzz.vmd", &v, &err) == KIRE_OK) {
        FILE *f = fopen("/dev/null", "w");
        if (f) {
            kire_vmd_write_stream(f, &v, &err);
            fclose(f);
        }
        kire_mmd_model m;
        if (v.n_bone_keys < 10000 && kire_mmd_model_standard(&m, &err) == KIRE_OK) {
            float *wp = malloc((size_t)m.n_bones * 3 * sizeof(float));
            if (wp) kire_mmd_pose(&m, &v, v.n_bone_keys ? v.bone_keys[0].frame : 0, wp, &err);
            free(wp);
            kire_mmd_model_free(&m);
        }
        kire_vmd_free(&v);
    }
    return 0;
}

/* PMX / PMD: a model that parses must pose under an empty motion. */
static inline int fuzz_pmx(const uint8_t *data, size_t size)
{
    kire_mmd_model m;
    kire_error err;
    if (kire_mmd_model_parse(data, size, "fuzz.pmx", &m, &err) == KIRE_OK) {
        kire_vmd v = {0};
        float *wp = malloc((size_t)(m.n_bones + 1) * 3 * sizeof(float));
        if (wp) kire_mmd_pose(&m, &v, 0, wp, &err);
        free(wp);
        kire_mmd_model_free(&m);
    }
    return 0;
}

#endif
