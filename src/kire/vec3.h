/*
 * kire/vec3.h — small double-precision 3-vector helpers shared by the
 * stages that work on points (the fit, the silhouette estimator's lift),
 * and two-bone IK on points: bone lengths exact, the middle joint on the
 * side of a hint.
 */
#ifndef KIRE_VEC3_H
#define KIRE_VEC3_H

#include <math.h>

typedef struct { double x, y, z; } v3;
static inline v3 V(double x, double y, double z) { v3 r = {x, y, z}; return r; }
static inline v3 add(v3 a, v3 b) { return V(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline v3 sub(v3 a, v3 b) { return V(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline v3 mul(v3 a, double s) { return V(a.x * s, a.y * s, a.z * s); }
static inline double dot(v3 a, v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline v3 cross(v3 a, v3 b) { return V(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x); }
static inline double len(v3 a) { return sqrt(dot(a, a)); }
static inline v3 unit(v3 a)
{
    double l = len(a);
    return l > 1e-12 ? mul(a, 1.0 / l) : V(0, 0, 0);
}
static inline v3 mid(v3 a, v3 b) { return mul(add(a, b), 0.5); }
static inline v3 lerp3(v3 a, v3 b, double w) { return add(a, mul(sub(b, a), w)); }

/* Two-bone IK: from root A with bone lengths l1, l2 toward end target E, the
 * middle joint on the side of hint M. Returns the middle joint; *end gets
 * the reached end (E itself unless out of reach). */
static inline v3 kire_v3_two_bone(v3 A, v3 E, v3 M, double l1, double l2, v3 bend_fallback, v3 *end)
{
    v3 d = sub(E, A);
    double dl = len(d);
    double lo = fabs(l1 - l2) + 1e-4, hi = (l1 + l2) * 0.9999;
    v3 u = dl > 1e-9 ? mul(d, 1.0 / dl) : unit(sub(M, A));
    if (dl < lo) dl = lo;
    if (dl > hi) dl = hi;
    *end = add(A, mul(u, dl));
    v3 h = sub(M, A);
    v3 perp = sub(h, mul(u, dot(h, u)));
    if (len(perp) < 1e-3 * (l1 + l2)) perp = cross(bend_fallback, u); /* hint on the line: keep last plane */
    perp = unit(perp);
    double a = (l1 * l1 - l2 * l2 + dl * dl) / (2 * dl);
    double hh = sqrt(fmax(0, l1 * l1 - a * a));
    return add(A, add(mul(u, a), mul(perp, hh)));
}

#endif
