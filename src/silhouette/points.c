/*
 * points.c — the five tracked feature points (head, hands, feet) of the
 * silhouette estimator: each frame's candidates (contour maxima and skin
 * regions) are assigned to the points by a minimum-cost assignment against
 * each point's prediction (carried with the body, plus its own velocity),
 * with the body's layout as a prior: the head above the shoulders, feet
 * below the hips, skin for hands, left on the person's left side.
 *
 * Pixels, x right, y down. Distances in the costs are in body heights.
 */
#include "kire/silhouette.h"

#include <math.h>
#include <string.h>

const char *const kire_silhouette_point_names[KIRE_SIL_POINTS] = {"head", "left_hand", "right_hand", "left_foot",
                                                                  "right_foot"};

/* Where each point sits on a person standing, arms down, facing the camera: (across to the
 * person's left, up) from the hips, in body heights. */
static const double REST[KIRE_SIL_POINTS][2] = {{0, 0.45}, {0.13, -0.15}, {-0.13, -0.15}, {0.06, -0.53}, {-0.06, -0.53}};

#define INFEASIBLE 1e6
#define MISS_COST 6.0  /* not seen: as costly as a candidate 2.4 sigma from its prediction */

void kire_sil_body_frame(const kire_sil_features *f, double height_px, kire_sil_body *b)
{
    double ax = cos(f->axis_angle), ay = sin(f->axis_angle);
    double ux = ax, uy = ay;
    if (f->head >= 0) {
        double hx = f->extrema[f->head].x - f->cx, hy = f->extrema[f->head].y - f->cy, hn = hypot(hx, hy);
        if (hn > 1e-9) {
            hx /= hn, hy /= hn;
            double c = ax * hx + ay * hy;
            if (fabs(c) >= cos(35 * M_PI / 180)) ux = c > 0 ? ax : -ax, uy = c > 0 ? ay : -ay;
            else ux = hx, uy = hy; /* the long axis lies across (arms out): the head's direction is up */
        }
    } else if (uy > 0) ux = -ux, uy = -uy; /* no head: up is the image's up */
    b->ux = ux, b->uy = uy;
    b->rx = -uy, b->ry = ux;
    b->height_px = height_px;
    /* The hips sit a little below the silhouette's centroid (0.55 against 0.59 of the height). */
    b->hx = f->cx - 0.04 * height_px * ux;
    b->hy = f->cy - 0.04 * height_px * uy;
}

static void rest_point(const kire_sil_body *b, double facing, int k, double p[2])
{
    double a = REST[k][0] * facing * b->height_px, u = REST[k][1] * b->height_px;
    p[0] = b->hx + a * b->rx + u * b->ux;
    p[1] = b->hy + a * b->ry + u * b->uy;
}

void kire_sil_tracker_init(kire_sil_tracker *t, const double (*seeds)[2])
{
    memset(t, 0, sizeof *t);
    t->facing = 1;
    if (seeds) {
        t->have_seeds = 1;
        memcpy(t->seed, seeds, sizeof t->seed);
    }
}

/* The cost of candidate c for point k predicted at pred with spread sigma (body heights). */
static double cost_of(const kire_sil_body *b, double facing, int k, const double pred[2], double sigma,
                      const kire_sil_candidate *c)
{
    double dx = c->x - b->hx, dy = c->y - b->hy, H = b->height_px;
    double across = (dx * b->rx + dy * b->ry) / H * facing, up = (dx * b->ux + dy * b->uy) / H;
    double d = hypot(c->x - pred[0], c->y - pred[1]) / H / sigma;
    if (d > 3) return INFEASIBLE;
    double cost = d * d;
    int hand = k == KIRE_SIL_LEFT_HAND || k == KIRE_SIL_RIGHT_HAND, foot = k >= KIRE_SIL_LEFT_FOOT;
    if (k == KIRE_SIL_HEAD) {
        if (c->skin || (!c->is_head && up < 0.25)) return INFEASIBLE;
        if (c->is_head) cost -= 2;
    } else if (hand) {
        if (up < -0.4) return INFEASIBLE;
        if (c->skin || c->near_skin) cost -= 1;
        else if (up < -0.25) cost += 2; /* a low maximum is more likely a knee or a foot */
    } else if (foot) {
        if (c->skin || up > 0.15) return INFEASIBLE;
        if (c->near_skin) cost += 2;
        if (up > -0.3) cost += (up + 0.3) * 10; /* a raised foot: a kick, less likely than a hand */
    }
    if (k != KIRE_SIL_HEAD) {
        double side = (k == KIRE_SIL_LEFT_HAND || k == KIRE_SIL_LEFT_FOOT) ? 1 : -1;
        if (across * side < -0.04) cost += foot ? 2.0 : 1.0; /* on the other side of the body */
    }
    return cost;
}

/* Points lost for a while (LOST frames) may take a candidate the assignment left free wherever it is,
 * when it fits the body's layout: a foot low, a hand sticking out from the shoulders (or skin). The
 * main pass cannot, its gate being a few spreads around a prediction that has gone stale. */
#define LOST 5
static void recapture(const kire_sil_tracker *t, const kire_sil_body *b, const kire_sil_candidate *c, int n,
                      const double *cost, int m, int *col)
{
    enum { P = KIRE_SIL_POINTS, MAXC = 32 };
    int lost[P], nl = 0, freec[MAXC], nf = 0, taken[MAXC] = {0};
    for (int k = 0; k < P; k++)
        if (col[k] < n && cost[k * m + col[k]] < INFEASIBLE) taken[col[k]] = 1;
        else if (t->started && t->misses[k] >= LOST) lost[nl++] = k;
    for (int j = 0; j < n; j++)
        if (!taken[j]) freec[nf++] = j;
    if (!nl || !nf) return;
    const double H = b->height_px, sx = b->hx + 0.29 * H * b->ux, sy = b->hy + 0.29 * H * b->uy; /* shoulders */
    double rc[P * (MAXC + P)];
    int mm = nf + nl, rcol[P];
    for (int i = 0; i < nl; i++) {
        int k = lost[i];
        double rest[2];
        rest_point(b, t->facing, k, rest);
        for (int j = 0; j < nf; j++) {
            const kire_sil_candidate *q = &c[freec[j]];
            int hand = k == KIRE_SIL_LEFT_HAND || k == KIRE_SIL_RIGHT_HAND;
            double up = ((q->x - b->hx) * b->ux + (q->y - b->hy) * b->uy) / H;
            int fits = hand ? q->skin || hypot(q->x - sx, q->y - sy) >= 0.22 * H : k == KIRE_SIL_HEAD ? 1 : up < -0.3;
            rc[i * mm + j] = fits ? cost_of(b, t->facing, k, rest, 0.4, q) : INFEASIBLE;
        }
        for (int j = nf; j < mm; j++) rc[i * mm + j] = MISS_COST;
    }
    kire_assign_min_cost(rc, nl, mm, rcol);
    for (int i = 0; i < nl; i++)
        if (rcol[i] < nf && rc[i * mm + rcol[i]] < MISS_COST) col[lost[i]] = freec[rcol[i]];
}

void kire_sil_tracker_step(kire_sil_tracker *t, const kire_sil_body *b, const kire_sil_candidate *c, int n,
                           float point[KIRE_SIL_POINTS][2], int found[KIRE_SIL_POINTS])
{
    enum { P = KIRE_SIL_POINTS, MAXC = 32 };
    if (n > MAXC) n = MAXC;
    if (!t->started && t->have_seeds) {
        double a = 0;
        for (int s = 0; s < 2; s++) {
            a += (t->seed[1 + 2 * s][0] - t->seed[2 + 2 * s][0]) * b->rx + (t->seed[1 + 2 * s][1] - t->seed[2 + 2 * s][1]) * b->ry;
        }
        t->facing = a < 0 ? -1 : 1; /* the seeds' left points on the image's left: the person faces away */
    }
    double pred[P][2], sigma[P];
    for (int k = 0; k < P; k++) {
        if (!t->started) {
            if (t->have_seeds) pred[k][0] = t->seed[k][0], pred[k][1] = t->seed[k][1], sigma[k] = 0.08;
            else rest_point(b, t->facing, k, pred[k]), sigma[k] = 0.25;
            continue;
        }
        /* Carried with the body (its hips), plus most of its own last step. */
        pred[k][0] = t->pos[k][0] + (b->hx - t->last_cx) + 0.7 * t->vel[k][0];
        pred[k][1] = t->pos[k][1] + (b->hy - t->last_cy) + 0.7 * t->vel[k][1];
        double speed = hypot(t->vel[k][0], t->vel[k][1]) / b->height_px;
        /* Wider while not seen, but not so wide that a hidden hand jumps to a shoulder's bump. */
        sigma[k] = fmin(0.3, 0.06 + speed + fmin(0.09, 0.015 * t->misses[k]));
    }
    double cost[P * (MAXC + P)];
    int m = n + P, col[P];
    for (int k = 0; k < P; k++) {
        for (int j = 0; j < n; j++) cost[k * m + j] = cost_of(b, t->facing, k, pred[k], sigma[k], &c[j]);
        for (int j = n; j < m; j++) cost[k * m + j] = MISS_COST;
    }
    kire_assign_min_cost(cost, P, m, col);
    recapture(t, b, c, n, cost, m, col);
    for (int k = 0; k < P; k++) {
        double prev[2] = {t->pos[k][0] + (b->hx - t->last_cx), t->pos[k][1] + (b->hy - t->last_cy)};
        if (col[k] < n && (cost[k * m + col[k]] < INFEASIBLE || t->misses[k] >= LOST)) {
            double nx = c[col[k]].x, ny = c[col[k]].y;
            if (t->started) {
                t->vel[k][0] = 0.5 * t->vel[k][0] + 0.5 * (nx - prev[0]);
                t->vel[k][1] = 0.5 * t->vel[k][1] + 0.5 * (ny - prev[1]);
            }
            t->pos[k][0] = nx, t->pos[k][1] = ny;
            t->misses[k] = 0;
            found[k] = 1;
        } else {
            t->pos[k][0] = pred[k][0], t->pos[k][1] = pred[k][1];
            t->vel[k][0] *= 0.5, t->vel[k][1] *= 0.5;
            t->misses[k]++;
            found[k] = 0;
            if (t->misses[k] > 10) { /* lost for a while: drift back to where the body holds it at rest */
                double r[2];
                rest_point(b, t->facing, k, r);
                t->pos[k][0] += 0.1 * (r[0] - t->pos[k][0]);
                t->pos[k][1] += 0.1 * (r[1] - t->pos[k][1]);
            }
        }
        point[k][0] = (float)t->pos[k][0];
        point[k][1] = (float)t->pos[k][1];
    }
    t->last_cx = b->hx, t->last_cy = b->hy;
    t->started = 1;
}

/* The Hungarian method (shortest augmenting paths with potentials), rows 1..n, columns 1..m. */
void kire_assign_min_cost(const double *cost, int n, int m, int *col)
{
    enum { MAXM = 64 };
    double u[MAXM + 1] = {0}, v[MAXM + 1] = {0}, minv[MAXM + 1];
    int p[MAXM + 1] = {0}, way[MAXM + 1] = {0}, used[MAXM + 1];
    for (int i = 1; i <= n; i++) {
        p[0] = i;
        int j0 = 0;
        for (int j = 0; j <= m; j++) minv[j] = INFINITY, used[j] = 0;
        do {
            used[j0] = 1;
            int i0 = p[j0], j1 = 0;
            double delta = INFINITY;
            for (int j = 1; j <= m; j++) {
                if (used[j]) continue;
                double cur = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
                if (cur < minv[j]) minv[j] = cur, way[j] = j0;
                if (minv[j] < delta) delta = minv[j], j1 = j;
            }
            for (int j = 0; j <= m; j++) {
                if (used[j]) u[p[j]] += delta, v[j] -= delta;
                else minv[j] -= delta;
            }
            j0 = j1;
        } while (p[j0] != 0);
        do {
            int j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
        } while (j0);
    }
    for (int j = 1; j <= m; j++)
        if (p[j]) col[p[j] - 1] = j - 1;
}
