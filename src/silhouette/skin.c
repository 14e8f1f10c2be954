/*
 * skin.c — skin-colour regions (seed method, stage 2): a Gaussian chroma
 * model in (Cb, Cr) learned from the face disk of the first frames, and
 * the connected skin regions of the silhouette other than the face: the
 * hands, also where they are in front of the body and off the contour.
 */
#include "kire/image.h"
#include "kire/silhouette.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ITU-R BT.601 chroma of an RGB pixel, 0..255 around 128. */
static void chroma(const uint8_t *p, double *cb, double *cr)
{
    *cb = 128 - 0.168736 * p[0] - 0.331264 * p[1] + 0.5 * p[2];
    *cr = 128 + 0.5 * p[0] - 0.418688 * p[1] - 0.081312 * p[2];
}

void kire_skin_learn(kire_skin_model *m, const kire_image *img, const unsigned char *mask, double cx, double cy,
                     double radius)
{
    const int W = img->width, H = img->height;
    int x0 = (int)fmax(0, floor(cx - radius)), x1 = (int)fmin(W - 1, ceil(cx + radius));
    int y0 = (int)fmax(0, floor(cy - radius)), y1 = (int)fmin(H - 1, ceil(cy + radius));
    int n = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            if (!mask[(size_t)y * W + x] || (x - cx) * (x - cx) + (y - cy) * (y - cy) > radius * radius) continue;
            const uint8_t *p = img->data + (size_t)y * img->stride + 3 * x;
            if (p[0] + p[1] + p[2] < 90) continue; /* eyes, brows, hair: too dark for their chroma to mean much */
            double cb, cr;
            chroma(p, &cb, &cr);
            m->sum[0] += cb;
            m->sum[1] += cr;
            m->sum2[0] += cb * cb;
            m->sum2[1] += cb * cr;
            m->sum2[2] += cr * cr;
            n++;
        }
    m->samples += n;
    m->frames += n > 0;
}

int kire_skin_finish(kire_skin_model *m)
{
    if (m->samples < 50) return 0;
    double n = m->samples;
    m->mean[0] = m->sum[0] / n;
    m->mean[1] = m->sum[1] / n;
    /* The covariance, widened by 3 levels of chroma each way (compression noise, shading). */
    double a = m->sum2[0] / n - m->mean[0] * m->mean[0] + 9, b = m->sum2[1] / n - m->mean[0] * m->mean[1],
           c = m->sum2[2] / n - m->mean[1] * m->mean[1] + 9;
    double det = a * c - b * b;
    if (det <= 1e-9) return 0;
    m->cov[0] = a, m->cov[1] = b, m->cov[2] = c;
    m->icov[0] = c / det, m->icov[1] = -b / det, m->icov[2] = a / det;
    /* A grey face (a mannequin, a mask, hair from behind) has no chroma to tell skin from clothes by. */
    return hypot(m->mean[0] - 128, m->mean[1] - 128) >= 6;
}

static int is_skin(const kire_skin_model *m, const uint8_t *p)
{
    if (p[0] + p[1] + p[2] < 90) return 0;
    double cb, cr;
    chroma(p, &cb, &cr);
    double u = cb - m->mean[0], v = cr - m->mean[1];
    return m->icov[0] * u * u + 2 * m->icov[1] * u * v + m->icov[2] * v * v < 9.0; /* within 3 sigma */
}

double kire_skin_fraction(const kire_skin_model *m, const kire_image *img, const unsigned char *mask, double cx, double cy,
                          double radius)
{
    const int W = img->width, H = img->height;
    int x0 = (int)fmax(0, floor(cx - radius)), x1 = (int)fmin(W - 1, ceil(cx + radius));
    int y0 = (int)fmax(0, floor(cy - radius)), y1 = (int)fmin(H - 1, ceil(cy + radius));
    int n = 0, skin = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            if (!mask[(size_t)y * W + x] || (x - cx) * (x - cx) + (y - cy) * (y - cy) > radius * radius) continue;
            n++;
            skin += is_skin(m, img->data + (size_t)y * img->stride + 3 * x);
        }
    return n ? (double)skin / n : -1;
}

int kire_skin_regions(const kire_skin_model *m, const kire_image *img, const unsigned char *mask, double fx, double fy,
                      double face_r, int min_area, int *work, kire_skin_region *out, int max)
{
    const int W = img->width, H = img->height;
    int *label = work, *stack = work + (size_t)W * H;
    int person = 0, skin = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t i = (size_t)y * W + x;
            label[i] = 0;
            if (!mask[i]) continue;
            person++;
            if (is_skin(m, img->data + (size_t)y * img->stride + 3 * x)) label[i] = -1, skin++;
        }
    if (!person || skin > person / 2) return 0; /* the model does not separate skin from the rest */
    int n = 0, next = 0;
    for (int i = 0; i < W * H; i++) {
        if (label[i] != -1) continue;
        int top = 0, area = 0;
        double sx = 0, sy = 0;
        label[i] = ++next;
        stack[top++] = i;
        while (top) {
            int p = stack[--top], x = p % W, y = p / W;
            area++, sx += x, sy += y;
            static const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
            for (int d = 0; d < 4; d++) {
                int qx = x + dx[d], qy = y + dy[d];
                if (qx < 0 || qy < 0 || qx >= W || qy >= H || label[qy * W + qx] != -1) continue;
                label[qy * W + qx] = next;
                stack[top++] = qy * W + qx;
            }
        }
        kire_skin_region r = {(float)(sx / area), (float)(sy / area), area};
        if (area < min_area || hypot(r.x - fx, r.y - fy) < face_r) continue; /* specks; the face */
        if (n < max) out[n++] = r;
        else if (out[max - 1].area < area) out[max - 1] = r;
        else continue;
        for (int k = n - 1; k > 0 && out[k - 1].area < out[k].area; k--) {
            kire_skin_region t = out[k];
            out[k] = out[k - 1], out[k - 1] = t;
        }
    }
    return n;
}
