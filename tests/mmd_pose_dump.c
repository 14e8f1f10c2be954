/*
 * mmd_pose_dump.c — the test helper for tests/mmd_player_test.sh: prints
 * "frame bone x y z" (model units, three.js's right-handed axes: z negated)
 * of where Kire's VMD puts each bone asked for: its forward kinematics, and
 * for an ankle the 足ＩＫ target MMD's leg IK brings it to.
 * usage: mmd_pose_dump MODEL.pmx|pmd MOTION.vmd BONES(comma) FRAME...
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kire.h"

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: mmd_pose_dump MODEL MOTION.vmd BONES FRAME...\n");
        return 2;
    }
    kire_mmd_model m;
    kire_vmd v;
    kire_error err;
    if (kire_mmd_model_read(argv[1], &m, &err) || kire_vmd_read(argv[2], &v, &err)) {
        fprintf(stderr, "mmd_pose_dump: %s\n", err.msg);
        return 1;
    }
    float *wp = malloc((size_t)m.n_bones * 3 * sizeof(float));
    for (int a = 4; a < argc; a++) {
        uint32_t f = (uint32_t)atoi(argv[a]);
        if (kire_mmd_pose(&m, &v, f, wp, &err)) return 1;
        char list[4096];
        snprintf(list, sizeof list, "%s", argv[3]);
        for (char *save = NULL, *n = strtok_r(list, ",", &save); n; n = strtok_r(NULL, ",", &save)) {
            int b = kire_mmd_bone_find(&m, n);
            if (b < 0) continue;
            int src = b;
            if (strstr(n, "足首")) { /* the ankle goes where its leg IK takes it */
                char ik[64];
                snprintf(ik, sizeof ik, "%.*s足ＩＫ", (int)strlen("左"), n);
                int k = kire_mmd_bone_find(&m, ik);
                if (k >= 0) src = k;
            }
            printf("%u %s %.5f %.5f %.5f\n", f, n, wp[src * 3], wp[src * 3 + 1], -wp[src * 3 + 2]);
        }
    }
    free(wp);
    kire_vmd_free(&v);
    kire_mmd_model_free(&m);
    return 0;
}
