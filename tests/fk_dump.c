/* fk_dump.c — prints the world position (m) of every joint of a BVH at the
 * given frames, one "frame joint x y z" line each, from Kire's forward
 * kinematics (used by tests/blender_test.sh to compare with Blender). */
#include <stdio.h>
#include <stdlib.h>

#include "kire.h"

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: fk_dump FILE.bvh FRAME...\n");
        return 2;
    }
    kire_motion m;
    kire_error err;
    if (kire_bvh_read(argv[1], NULL, &m, &err)) {
        fprintf(stderr, "fk_dump: %s\n", err.msg);
        return 1;
    }
    const int J = m.skel.n_joints;
    float *wp = malloc((size_t)m.n_frames * J * 3 * sizeof(float));
    if (!wp) return 1;
    if (kire_motion_fk(&m, wp, NULL)) return 1;
    for (int a = 2; a < argc; a++) {
        int f = atoi(argv[a]);
        if (f < 0 || f >= m.n_frames) continue;
        for (int j = 0; j < J; j++) {
            const float *p = &wp[((size_t)f * J + j) * 3];
            printf("%d %s %.6f %.6f %.6f\n", f, m.skel.name[j], p[0], p[1], p[2]);
        }
    }
    free(wp);
    kire_motion_free(&m);
    return 0;
}
