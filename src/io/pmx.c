/*
 * pmx.c — MMD models: PMX 2.0/2.1 and PMD 1.0, read for their bones, IK
 * chains and rigid bodies (the mesh is skipped, its sizes checked). Every
 * count, index and length is checked against the file: a truncated or
 * corrupt model gives KIRE_ERR_FORMAT, never a read past the end.
 */
#include "kire/io.h"
#include "bytes.h"
#include "kire/mmd.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct reader {
    kire_bytes b;
    int utf8;                       /* PMX text encoding: 0 UTF-16LE, 1 UTF-8 */
    int vsize, tsize, msize, bsize, morph_size, rsize; /* PMX index sizes */
} reader;

static kire_status skip(reader *r, size_t k, const char *what)
{
    kire_status st = kire_bytes_need(&r->b, k, what);
    if (!st) r->b.off += k;
    return st;
}

/* A signed PMX index of size bytes (1, 2 or 4); -1 is none. */
static int index_of(reader *r, int size)
{
    if (size == 1) return (int8_t)r->b.p[r->b.off++];
    if (size == 2) return (int16_t)kire_bytes_u16(&r->b);
    return (int32_t)kire_bytes_u32(&r->b);
}

/* PMX text: u32 byte length, UTF-16LE or UTF-8; out (may be NULL) gets UTF-8, cut to cap. */
static kire_status text(reader *r, char *out, size_t cap, const char *what)
{
    uint32_t len;
    kire_status st = kire_bytes_count(&r->b, 1, what, &len);
    if (st) return st;
    const unsigned char *s = r->b.p + r->b.off;
    r->b.off += len;
    if (!out) return KIRE_OK;
    size_t o = 0;
    if (r->utf8) {
        for (uint32_t i = 0; i < len && o + 1 < cap; i++) out[o++] = (char)s[i];
    } else {
        for (uint32_t i = 0; i + 1 < len;) {
            uint32_t c = s[i] | s[i + 1] << 8;
            i += 2;
            if (c >= 0xD800 && c < 0xDC00 && i + 1 < len) { /* a surrogate pair */
                uint32_t d = s[i] | s[i + 1] << 8;
                i += 2;
                c = 0x10000 + ((c - 0xD800) << 10) + (d - 0xDC00);
            }
            unsigned char b[4];
            int k = c < 0x80 ? 1 : c < 0x800 ? 2 : c < 0x10000 ? 3 : 4;
            if (k == 1) b[0] = (unsigned char)c;
            else if (k == 2) b[0] = (unsigned char)(0xC0 | c >> 6), b[1] = (unsigned char)(0x80 | (c & 0x3F));
            else if (k == 3)
                b[0] = (unsigned char)(0xE0 | c >> 12), b[1] = (unsigned char)(0x80 | (c >> 6 & 0x3F)), b[2] = (unsigned char)(0x80 | (c & 0x3F));
            else
                b[0] = (unsigned char)(0xF0 | c >> 18), b[1] = (unsigned char)(0x80 | (c >> 12 & 0x3F)),
                b[2] = (unsigned char)(0x80 | (c >> 6 & 0x3F)), b[3] = (unsigned char)(0x80 | (c & 0x3F));
            if (o + (size_t)k + 1 > cap) break;
            memcpy(out + o, b, (size_t)k);
            o += (size_t)k;
        }
    }
    out[o] = '\0';
    return KIRE_OK;
}

/* ---- PMX ---- */
static kire_status pmx_vertices(reader *r, int n_uv)
{
    uint32_t n;
    kire_status st = kire_bytes_count(&r->b, 36, "vertices", &n);
    for (uint32_t i = 0; i < n && !st; i++) {
        if ((st = skip(r, 32 + 16 * (size_t)n_uv, "a vertex"))) break;
        if ((st = kire_bytes_need(&r->b, 1, "a vertex weight"))) break;
        int type = r->b.p[r->b.off++], b = r->bsize;
        size_t w = type == 0 ? (size_t)b : type == 1 ? 2 * (size_t)b + 4 : type == 2 || type == 4 ? 4 * (size_t)b + 16
                 : type == 3 ? 2 * (size_t)b + 4 + 36 : 0;
        if (!w) return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: vertex %u has weight type %d: corrupt model", r->b.name, i, type);
        st = skip(r, w + 4, "a vertex weight");
    }
    return st;
}

static kire_status pmx_materials(reader *r)
{
    uint32_t n;
    kire_status st = kire_bytes_count(&r->b, 4, "textures", &n);
    for (uint32_t i = 0; i < n && !st; i++) st = text(r, NULL, 0, "a texture path");
    if (!st) st = kire_bytes_count(&r->b, 8, "materials", &n);
    for (uint32_t i = 0; i < n && !st; i++) {
        if ((st = text(r, NULL, 0, "a material name")) || (st = text(r, NULL, 0, "a material name"))) break;
        if ((st = skip(r, 16 + 12 + 4 + 12 + 1 + 16 + 4 + 2 * (size_t)r->tsize + 1, "a material"))) break;
        if ((st = kire_bytes_need(&r->b, 1, "a material toon"))) break;
        int shared = r->b.p[r->b.off++];
        if ((st = skip(r, shared ? 1 : (size_t)r->tsize, "a material toon"))) break;
        if ((st = text(r, NULL, 0, "a material memo"))) break;
        st = skip(r, 4, "a material face count");
    }
    return st;
}

static kire_status pmx_bone(reader *r, kire_mmd_model *m, int i)
{
    kire_mmd_bone *b = &m->bone[i];
    kire_status st = text(r, b->name, sizeof b->name, "a bone name");
    if (!st) st = text(r, NULL, 0, "a bone name");
    if (!st) st = kire_bytes_need(&r->b, 12 + (size_t)r->bsize + 4 + 2, "a bone");
    if (st) return st;
    for (int c = 0; c < 3; c++) b->pos[c] = kire_bytes_f32(&r->b);
    b->parent = index_of(r, r->bsize);
    r->b.off += 4; /* deform layer */
    b->flags = kire_bytes_u16(&r->b);
    b->ik_target = -1;
    size_t extra = (b->flags & 0x0001 ? (size_t)r->bsize : 12) + (b->flags & 0x0300 ? (size_t)r->bsize + 4 : 0) +
                   (b->flags & 0x0400 ? 12 : 0) + (b->flags & 0x0800 ? 24 : 0) + (b->flags & 0x2000 ? 4 : 0);
    if ((st = skip(r, extra, "a bone"))) return st;
    if (!(b->flags & 0x0020)) return KIRE_OK;
    if ((st = kire_bytes_need(&r->b, (size_t)r->bsize + 12, "a bone's IK"))) return st;
    b->ik_target = index_of(r, r->bsize);
    b->ik_loops = (int32_t)kire_bytes_u32(&r->b);
    b->ik_limit = kire_bytes_f32(&r->b);
    uint32_t nl;
    if ((st = kire_bytes_count(&r->b, (size_t)r->bsize + 1, "IK links", &nl))) return st;
    b->links = calloc(nl ? nl : 1, sizeof *b->links);
    if (!b->links) return kire_error_set(r->b.err, KIRE_ERR_NOMEM, "out of memory for IK links");
    for (uint32_t k = 0; k < nl; k++) {
        if ((st = kire_bytes_need(&r->b, (size_t)r->bsize + 1, "an IK link"))) return st;
        kire_mmd_ik_link *L = &b->links[k];
        L->bone = index_of(r, r->bsize);
        L->has_limit = r->b.p[r->b.off++];
        b->n_links = (int)k + 1;
        if (!L->has_limit) continue;
        if ((st = kire_bytes_need(&r->b, 24, "an IK link's limits"))) return st;
        for (int c = 0; c < 3; c++) L->lo[c] = kire_bytes_f32(&r->b);
        for (int c = 0; c < 3; c++) L->hi[c] = kire_bytes_f32(&r->b);
    }
    return KIRE_OK;
}

/* Morphs and display frames, skipped to reach the rigid bodies. */
static kire_status pmx_skip_morphs(reader *r)
{
    uint32_t n;
    kire_status st = kire_bytes_count(&r->b, 10, "morphs", &n);
    for (uint32_t i = 0; i < n && !st; i++) {
        if ((st = text(r, NULL, 0, "a morph name")) || (st = text(r, NULL, 0, "a morph name"))) break;
        if ((st = kire_bytes_need(&r->b, 2, "a morph"))) break;
        r->b.off++; /* panel */
        int type = r->b.p[r->b.off++];
        uint32_t k;
        size_t rec = type == 0 ? (size_t)r->morph_size + 4 : type == 1 ? (size_t)r->vsize + 12 : type == 2 ? (size_t)r->bsize + 28
                   : type >= 3 && type <= 7 ? (size_t)r->vsize + 16 : type == 8 ? (size_t)r->msize + 113
                   : type == 9 ? (size_t)r->morph_size + 4 : type == 10 ? (size_t)r->rsize + 25 : 0;
        if (!rec) return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: morph %u has type %d: corrupt model", r->b.name, i, type);
        if ((st = kire_bytes_count(&r->b, rec, "morph offsets", &k))) break;
        r->b.off += (size_t)k * rec;
    }
    if (!st) st = kire_bytes_count(&r->b, 9, "display frames", &n);
    for (uint32_t i = 0; i < n && !st; i++) {
        if ((st = text(r, NULL, 0, "a display frame name")) || (st = text(r, NULL, 0, "a display frame name"))) break;
        uint32_t k;
        if ((st = skip(r, 1, "a display frame")) || (st = kire_bytes_count(&r->b, 2, "display frame entries", &k))) break;
        for (uint32_t j = 0; j < k && !st; j++) {
            if ((st = kire_bytes_need(&r->b, 1, "a display frame entry"))) break;
            int kind = r->b.p[r->b.off++];
            st = skip(r, kind ? (size_t)r->morph_size : (size_t)r->bsize, "a display frame entry");
        }
    }
    return st;
}

static kire_status pmx_rigid(reader *r, kire_mmd_model *m)
{
    uint32_t n;
    kire_status st = kire_bytes_count(&r->b, 8 + (size_t)r->bsize + 4 + 60, "rigid bodies", &n);
    if (st) return st;
    m->rigid = calloc(n ? n : 1, sizeof *m->rigid);
    if (!m->rigid) return kire_error_set(r->b.err, KIRE_ERR_NOMEM, "out of memory for rigid bodies");
    for (uint32_t i = 0; i < n; i++) {
        kire_mmd_rigid *g = &m->rigid[i];
        if ((st = text(r, g->name, sizeof g->name, "a rigid body name")) || (st = text(r, NULL, 0, "a rigid body name"))) return st;
        if ((st = kire_bytes_need(&r->b, (size_t)r->bsize + 4 + 36 + 21, "a rigid body"))) return st;
        g->bone = index_of(r, r->bsize);
        r->b.off += 3; /* group, non-collision mask */
        g->shape = r->b.p[r->b.off++];
        for (int c = 0; c < 3; c++) g->size[c] = kire_bytes_f32(&r->b);
        for (int c = 0; c < 3; c++) g->pos[c] = kire_bytes_f32(&r->b);
        for (int c = 0; c < 3; c++) g->rot[c] = kire_bytes_f32(&r->b);
        r->b.off += 20 + 1; /* mass, damping, restitution, friction; physics mode */
        if (g->bone >= m->n_bones) g->bone = -1;
        m->n_rigid = (int)i + 1;
    }
    return KIRE_OK;
}

static kire_status parse_pmx(reader *r, kire_mmd_model *m)
{
    kire_status st = kire_bytes_need(&r->b, 9, "the PMX header");
    if (st) return st;
    r->b.off = 8;
    int nglob = r->b.p[r->b.off++];
    if (nglob < 8 || (st = kire_bytes_need(&r->b, (size_t)nglob, "the PMX header"))) return st ? st : kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: a PMX header with %d globals: corrupt", r->b.name, nglob);
    const unsigned char *g = r->b.p + r->b.off;
    r->b.off += (size_t)nglob;
    r->utf8 = g[0] == 1;
    int n_uv = g[1];
    r->vsize = g[2], r->tsize = g[3], r->msize = g[4], r->bsize = g[5], r->morph_size = g[6], r->rsize = g[7];
    for (int k = 2; k < 8; k++)
        if (g[k] != 1 && g[k] != 2 && g[k] != 4)
            return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: a PMX index size of %d bytes: corrupt model", r->b.name, g[k]);
    if (n_uv > 4) return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: %d extra UVs (PMX allows 4): corrupt model", r->b.name, n_uv);
    if ((st = text(r, m->name, sizeof m->name, "the model name"))) return st;
    for (int k = 0; k < 3 && !st; k++) st = text(r, NULL, 0, "the model comments");
    if (!st) st = pmx_vertices(r, n_uv);
    uint32_t nf;
    if (!st && !(st = kire_bytes_count(&r->b, (size_t)r->vsize, "face indices", &nf))) r->b.off += (size_t)nf * (size_t)r->vsize;
    if (!st) st = pmx_materials(r);
    uint32_t nb;
    if (!st) st = kire_bytes_count(&r->b, 20, "bones", &nb);
    if (st) return st;
    m->bone = calloc(nb ? nb : 1, sizeof *m->bone);
    if (!m->bone) return kire_error_set(r->b.err, KIRE_ERR_NOMEM, "out of memory for %u bones", nb);
    for (uint32_t i = 0; i < nb && !st; i++) {
        m->n_bones = (int)i + 1;
        st = pmx_bone(r, m, (int)i);
    }
    /* Rigid bodies come after morphs and display frames; a model cut there keeps its bones. */
    if (!st && r->b.off < r->b.n && !(st = pmx_skip_morphs(r))) st = pmx_rigid(r, m);
    return st;
}

/* ---- PMD ---- */
static kire_status pmd_name(reader *r, size_t len, char *out, size_t cap)
{
    kire_status st = kire_sjis_decode(r->b.p + r->b.off, len, out, cap, r->b.err);
    r->b.off += len;
    if (st) return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: a name at byte %zu is not Shift-JIS", r->b.name, r->b.off - len);
    return KIRE_OK;
}

static kire_status parse_pmd(reader *r, kire_mmd_model *m)
{
    kire_status st = kire_bytes_need(&r->b, 283, "the PMD header");
    if (st) return st;
    r->b.off = 7;
    if ((st = pmd_name(r, 20, m->name, sizeof m->name))) return st;
    r->b.off += 256;
    uint32_t nv, nf, nm;
    if ((st = kire_bytes_count(&r->b, 38, "vertices", &nv))) return st;
    r->b.off += (size_t)nv * 38;
    if ((st = kire_bytes_count(&r->b, 2, "face indices", &nf))) return st;
    r->b.off += (size_t)nf * 2;
    if ((st = kire_bytes_count(&r->b, 70, "materials", &nm))) return st;
    r->b.off += (size_t)nm * 70;
    if ((st = kire_bytes_need(&r->b, 2, "the bone count"))) return st;
    int nb = kire_bytes_u16(&r->b);
    if ((st = kire_bytes_need(&r->b, (size_t)nb * 39, "bones"))) return st;
    m->bone = calloc(nb ? (size_t)nb : 1, sizeof *m->bone);
    if (!m->bone) return kire_error_set(r->b.err, KIRE_ERR_NOMEM, "out of memory for %d bones", nb);
    m->n_bones = nb;
    for (int i = 0; i < nb; i++) {
        kire_mmd_bone *b = &m->bone[i];
        if ((st = pmd_name(r, 20, b->name, sizeof b->name))) return st;
        int parent = kire_bytes_u16(&r->b);
        b->parent = parent == 0xFFFF ? -1 : parent;
        r->b.off += 2; /* tail */
        int type = r->b.p[r->b.off++];
        r->b.off += 2; /* IK parent */
        for (int c = 0; c < 3; c++) b->pos[c] = kire_bytes_f32(&r->b);
        b->ik_target = -1;
        b->flags = (uint16_t)(type == 2 ? 0x0020 : 0);
    }
    if ((st = kire_bytes_need(&r->b, 2, "the IK count"))) return st;
    int nik = kire_bytes_u16(&r->b);
    for (int k = 0; k < nik; k++) {
        if ((st = kire_bytes_need(&r->b, 11, "an IK chain"))) return st;
        int ik = kire_bytes_u16(&r->b), target = kire_bytes_u16(&r->b), len = r->b.p[r->b.off++], loops = kire_bytes_u16(&r->b);
        float limit = kire_bytes_f32(&r->b);
        if ((st = kire_bytes_need(&r->b, (size_t)len * 2, "an IK chain"))) return st;
        if (ik >= nb || target >= nb) return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: IK chain %d names bone %d of %d: corrupt", r->b.name, k, ik >= nb ? ik : target, nb);
        kire_mmd_bone *b = &m->bone[ik];
        free(b->links);
        b->links = calloc(len ? (size_t)len : 1, sizeof *b->links);
        if (!b->links) return kire_error_set(r->b.err, KIRE_ERR_NOMEM, "out of memory for IK links");
        b->flags |= 0x0020;
        b->ik_target = target;
        b->ik_loops = loops;
        b->ik_limit = limit * 4.0f; /* PMD stores the per-iteration limit in units of 4 radians */
        b->n_links = len;
        for (int j = 0; j < len; j++) {
            b->links[j].bone = kire_bytes_u16(&r->b);
            if (b->links[j].bone >= nb) return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: IK link names bone %d of %d: corrupt", r->b.name, b->links[j].bone, nb);
            /* PMD's knees bend only one way, as MMD treats any bone named ひざ */
            if (strstr(m->bone[b->links[j].bone].name, "ひざ")) {
                b->links[j].has_limit = 1;
                b->links[j].lo[0] = -3.14159265f;
                b->links[j].hi[0] = -0.008727f;
            }
        }
    }
    return KIRE_OK;
}

static kire_status check_bones(reader *r, kire_mmd_model *m)
{
    for (int i = 0; i < m->n_bones; i++) {
        kire_mmd_bone *b = &m->bone[i];
        if (b->parent >= m->n_bones || b->parent < -1)
            return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: bone '%s' has parent %d of %d bones: corrupt model", r->b.name, b->name, b->parent, m->n_bones);
    }
    for (int i = 0; i < m->n_bones; i++) { /* no bone is its own ancestor */
        int p = m->bone[i].parent, steps = 0;
        while (p >= 0 && steps++ <= m->n_bones) p = m->bone[p].parent;
        if (p >= 0) return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: bone '%s' is its own ancestor: corrupt model", r->b.name, m->bone[i].name);
    }
    for (int i = 0; i < m->n_bones; i++) {
        kire_mmd_bone *b = &m->bone[i];
        if (b->ik_target >= m->n_bones) b->ik_target = -1;
        for (int k = 0; k < b->n_links; k++)
            if (b->links[k].bone < 0 || b->links[k].bone >= m->n_bones)
                return kire_error_set(r->b.err, KIRE_ERR_FORMAT, "%s: IK bone '%s' links bone %d of %d: corrupt model", r->b.name, b->name, b->links[k].bone, m->n_bones);
    }
    return KIRE_OK;
}

kire_status kire_mmd_model_parse(const unsigned char *data, size_t n, const char *name, kire_mmd_model *m, kire_error *err)
{
    memset(m, 0, sizeof *m);
    reader r = {{data, n, 0, name, "MMD model", err}, 0, 0, 0, 0, 0, 0, 0};
    kire_status st;
    if (n >= 4 && !memcmp(data, "PMX ", 4)) st = parse_pmx(&r, m);
    else if (n >= 3 && !memcmp(data, "Pmd", 3)) st = parse_pmd(&r, m);
    else return kire_error_set(err, KIRE_ERR_FORMAT, "%s is not an MMD model (no PMX or PMD header)", name);
    if (!st) st = check_bones(&r, m);
    if (st) kire_mmd_model_free(m);
    return st;
}

kire_status kire_mmd_model_read(const char *path, kire_mmd_model *m, kire_error *err)
{
    memset(m, 0, sizeof *m);
    char *buf;
    size_t n;
    kire_status st = kire_file_read(path, (size_t)1 << 30, "PMX or PMD model", &buf, &n, err);
    if (st) return st;
    st = kire_mmd_model_parse((const unsigned char *)buf, n, path, m, err);
    free(buf);
    return st;
}

void kire_mmd_model_free(kire_mmd_model *m)
{
    if (!m) return;
    for (int i = 0; i < m->n_bones; i++) free(m->bone[i].links);
    free(m->bone);
    free(m->rigid);
    memset(m, 0, sizeof *m);
}

int kire_mmd_bone_find(const kire_mmd_model *m, const char *name)
{
    for (int i = 0; i < m->n_bones; i++)
        if (!strcmp(m->bone[i].name, name)) return i;
    return -1;
}
