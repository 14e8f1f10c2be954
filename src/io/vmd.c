/*
 * vmd.c — VMD motion files (MikuMikuDance), every section, read with each
 * count and length checked against the file and written atomically.
 *
 * Layout (little-endian, no padding): magic[30] "Vocaloid Motion Data 0002"
 * (old files: "Vocaloid Motion Data file" with a 10-byte model name), model
 * name[20]; then u32-counted sections: bone keys (111 bytes: name[15],
 * frame u32, pos f32[3], rot f32[4] x y z w, interp u8[64]), morph keys
 * (23: name[15], frame, weight), camera (61), light (28), self-shadow (9),
 * property keys (frame u32, visible u8, u32 m, m x {name[20], enabled u8}).
 * Sections after the morphs may be missing in older files.
 */
#include "kire/io.h"
#include "bytes.h"
#include "kire/mmd.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Linear, as MikuMikuDance itself writes it: row 0 holds x1 y1 x2 y2 of X, Y, Z and
 * the rotation interleaved; each next row is the one before shifted by a byte, padded
 * with 1, 0, 0 (readers that take a channel from its own row, and those that take
 * all four from row 0, read the same curves). */
const uint8_t kire_vmd_interp_linear[64] = {
    20, 20, 20, 20, 20, 20, 20, 20, 107, 107, 107, 107, 107, 107, 107, 107,
    20, 20, 20, 20, 20, 20, 20, 107, 107, 107, 107, 107, 107, 107, 107, 1,
    20, 20, 20, 20, 20, 20, 107, 107, 107, 107, 107, 107, 107, 107, 1,   0,
    20, 20, 20, 20, 20, 107, 107, 107, 107, 107, 107, 107, 107, 1,   0,   0,
};

static const char MAGIC_NEW[] = "Vocaloid Motion Data 0002", MAGIC_OLD[] = "Vocaloid Motion Data file";

typedef kire_bytes reader;

/* A name field of len bytes: raw bytes kept, UTF-8 decoded. */
static kire_status get_name(reader *r, size_t len, uint8_t *raw, char *utf8)
{
    memcpy(raw, r->p + r->off, len);
    r->off += len;
    kire_status st = kire_sjis_decode(raw, len, utf8, KIRE_MMD_NAME_MAX, r->err);
    if (st) return kire_error_set(r->err, KIRE_ERR_FORMAT, "%s: a name at byte %zu is not Shift-JIS", r->name, r->off - len);
    return KIRE_OK;
}

static kire_status read_bones(reader *r, kire_vmd *v)
{
    uint32_t n;
    kire_status st = kire_bytes_count(r, 111, "bone keys", &n);
    if (st) return st;
    v->bone_keys = calloc(n ? n : 1, sizeof *v->bone_keys);
    if (!v->bone_keys) return kire_error_set(r->err, KIRE_ERR_NOMEM, "out of memory for %u bone keys", n);
    for (uint32_t i = 0; i < n; i++) {
        kire_vmd_bone_key *k = &v->bone_keys[i];
        if ((st = get_name(r, 15, k->sjis, k->name))) return st;
        k->frame = kire_bytes_u32(r);
        for (int c = 0; c < 3; c++) k->pos[c] = kire_bytes_f32(r);
        for (int c = 0; c < 4; c++) k->rot[c] = kire_bytes_f32(r);
        memcpy(k->interp, r->p + r->off, 64);
        r->off += 64;
        v->n_bone_keys = (int)i + 1;
    }
    return KIRE_OK;
}

static kire_status read_morphs(reader *r, kire_vmd *v)
{
    uint32_t n;
    kire_status st = kire_bytes_count(r, 23, "morph keys", &n);
    if (st) return st;
    v->morph_keys = calloc(n ? n : 1, sizeof *v->morph_keys);
    if (!v->morph_keys) return kire_error_set(r->err, KIRE_ERR_NOMEM, "out of memory for %u morph keys", n);
    for (uint32_t i = 0; i < n; i++) {
        kire_vmd_morph_key *k = &v->morph_keys[i];
        if ((st = get_name(r, 15, k->sjis, k->name))) return st;
        k->frame = kire_bytes_u32(r);
        k->weight = kire_bytes_f32(r);
        v->n_morph_keys = (int)i + 1;
    }
    return KIRE_OK;
}

/* Camera, light and self-shadow: fixed-size records kept as bytes. */
static kire_status read_raw(reader *r, size_t rec, const char *what, uint32_t *count, unsigned char **data)
{
    kire_status st = kire_bytes_count(r, rec, what, count);
    if (st) return st;
    *data = malloc(*count * rec + 1);
    if (!*data) return kire_error_set(r->err, KIRE_ERR_NOMEM, "out of memory for %u %s", *count, what);
    memcpy(*data, r->p + r->off, *count * rec);
    r->off += *count * rec;
    return KIRE_OK;
}

static kire_status read_properties(reader *r, kire_vmd *v)
{
    uint32_t n;
    kire_status st = kire_bytes_count(r, 9, "property keys", &n);
    if (st) return st;
    v->property_keys = calloc(n ? n : 1, sizeof *v->property_keys);
    if (!v->property_keys) return kire_error_set(r->err, KIRE_ERR_NOMEM, "out of memory for %u property keys", n);
    for (uint32_t i = 0; i < n; i++) {
        kire_vmd_property_key *k = &v->property_keys[i];
        if ((st = kire_bytes_need(r, 9, "a property key"))) return st;
        k->frame = kire_bytes_u32(r);
        k->visible = r->p[r->off++];
        uint32_t m;
        if ((st = kire_bytes_count(r, 21, "IK states", &m))) return st;
        k->ik = calloc(m ? m : 1, sizeof *k->ik);
        if (!k->ik) return kire_error_set(r->err, KIRE_ERR_NOMEM, "out of memory for %u IK states", m);
        v->n_property_keys = (int)i + 1;
        for (uint32_t j = 0; j < m; j++) {
            if ((st = get_name(r, 20, k->ik[j].sjis, k->ik[j].name))) return st;
            k->ik[j].enabled = r->p[r->off++];
            k->n_ik = (int)j + 1;
        }
    }
    return KIRE_OK;
}

kire_status kire_vmd_parse(const unsigned char *data, size_t n, const char *name, kire_vmd *v, kire_error *err)
{
    memset(v, 0, sizeof *v);
    reader r = {data, n, 0, name, "VMD file", err};
    if (n < 30 || (memcmp(data, MAGIC_NEW, sizeof MAGIC_NEW - 1) && memcmp(data, MAGIC_OLD, sizeof MAGIC_OLD - 1)))
        return kire_error_set(err, KIRE_ERR_FORMAT, "%s is not a VMD motion file (no 'Vocaloid Motion Data' header)", name);
    size_t name_len = memcmp(data, MAGIC_NEW, sizeof MAGIC_NEW - 1) ? 10 : 20;
    if (name_len == 20) memcpy(v->magic, data, 30); /* an old header is written back as a new one */
    r.off = 30;
    kire_status st = kire_bytes_need(&r, name_len, "the model name");
    if (!st) st = get_name(&r, name_len, v->model_sjis, v->model_name);
    if (!st) st = read_bones(&r, v);
    if (!st) v->n_sections = 1;
    if (!st && r.off < n && !(st = read_morphs(&r, v))) v->n_sections = 2;
    if (!st && r.off < n && !(st = read_raw(&r, 61, "camera keys", &v->n_camera, &v->camera))) v->n_sections = 3;
    if (!st && r.off < n && !(st = read_raw(&r, 28, "light keys", &v->n_light, &v->light))) v->n_sections = 4;
    if (!st && r.off < n && !(st = read_raw(&r, 9, "self-shadow keys", &v->n_shadow, &v->shadow))) v->n_sections = 5;
    if (!st && r.off < n && !(st = read_properties(&r, v))) v->n_sections = 6;
    if (!st && v->n_sections < 2) v->n_sections = 2; /* a bone section alone is written back with its morph count */
    if (st) kire_vmd_free(v);
    return st;
}

kire_status kire_vmd_read(const char *path, kire_vmd *v, kire_error *err)
{
    memset(v, 0, sizeof *v);
    char *buf;
    size_t n;
    kire_status st = kire_file_read(path, (size_t)1 << 31, "VMD", &buf, &n, err);
    if (st) return st;
    st = kire_vmd_parse((const unsigned char *)buf, n, path, v, err);
    free(buf);
    return st;
}

void kire_vmd_free(kire_vmd *v)
{
    if (!v) return;
    free(v->bone_keys);
    free(v->morph_keys);
    for (int i = 0; i < v->n_property_keys; i++) free(v->property_keys[i].ik);
    free(v->property_keys);
    free(v->camera);
    free(v->light);
    free(v->shadow);
    memset(v, 0, sizeof *v);
}

/* ---- writing ---- */
static void put_u32(FILE *f, uint32_t u)
{
    unsigned char b[4] = {(unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16), (unsigned char)(u >> 24)};
    fwrite(b, 1, 4, f);
}

static void put_f32(FILE *f, float x)
{
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    put_u32(f, u);
}

static int all_zero(const uint8_t *b, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (b[i]) return 0;
    return 1;
}

/* A name field: the file's own bytes, or name encoded and NUL-padded. */
static kire_status put_name(FILE *f, const uint8_t *raw, const char *name, size_t len, kire_error *err)
{
    uint8_t field[20] = {0};
    if (!all_zero(raw, len)) memcpy(field, raw, len);
    else {
        size_t used;
        kire_status st = kire_sjis_encode(name, field, len, &used, err);
        if (st) return st;
    }
    fwrite(field, 1, len, f);
    return KIRE_OK;
}

kire_status kire_vmd_write_stream(FILE *f, const kire_vmd *v, kire_error *err)
{
    char magic[30] = {0};
    if (!memcmp(v->magic, MAGIC_NEW, sizeof MAGIC_NEW - 1)) memcpy(magic, v->magic, 30);
    else memcpy(magic, MAGIC_NEW, sizeof MAGIC_NEW - 1);
    fwrite(magic, 1, 30, f);
    kire_status st = put_name(f, v->model_sjis, v->model_name, 20, err);
    if (st) return st;
    put_u32(f, (uint32_t)v->n_bone_keys);
    for (int i = 0; i < v->n_bone_keys && !st; i++) {
        const kire_vmd_bone_key *k = &v->bone_keys[i];
        if ((st = put_name(f, k->sjis, k->name, 15, err))) break;
        put_u32(f, k->frame);
        for (int c = 0; c < 3; c++) put_f32(f, k->pos[c]);
        for (int c = 0; c < 4; c++) put_f32(f, k->rot[c]);
        fwrite(k->interp, 1, 64, f);
    }
    int sections = v->n_sections ? v->n_sections : 6;
    if (st || sections < 2) return st;
    put_u32(f, (uint32_t)v->n_morph_keys);
    for (int i = 0; i < v->n_morph_keys && !st; i++) {
        const kire_vmd_morph_key *k = &v->morph_keys[i];
        if ((st = put_name(f, k->sjis, k->name, 15, err))) break;
        put_u32(f, k->frame);
        put_f32(f, k->weight);
    }
    static const size_t rec[3] = {61, 28, 9};
    const uint32_t counts[3] = {v->n_camera, v->n_light, v->n_shadow};
    const unsigned char *raw[3] = {v->camera, v->light, v->shadow};
    for (int s = 0; s < 3 && !st && sections >= 3 + s; s++) {
        put_u32(f, counts[s]);
        if (counts[s]) fwrite(raw[s], rec[s], counts[s], f);
    }
    if (st || sections < 6) return st;
    put_u32(f, (uint32_t)v->n_property_keys);
    for (int i = 0; i < v->n_property_keys && !st; i++) {
        const kire_vmd_property_key *k = &v->property_keys[i];
        put_u32(f, k->frame);
        fputc(k->visible, f);
        put_u32(f, (uint32_t)k->n_ik);
        for (int j = 0; j < k->n_ik && !st; j++) {
            if ((st = put_name(f, k->ik[j].sjis, k->ik[j].name, 20, err))) break;
            fputc(k->ik[j].enabled, f);
        }
    }
    return st;
}

kire_status kire_vmd_write(const char *path, const kire_vmd *v, int overwrite, kire_error *err)
{
    kire_atomic_file af;
    kire_status st = kire_atomic_open(&af, path, overwrite, err);
    if (st) return st;
    if ((st = kire_vmd_write_stream(af.f, v, err))) {
        kire_atomic_abort(&af);
        return st;
    }
    return kire_atomic_commit(&af, err);
}
