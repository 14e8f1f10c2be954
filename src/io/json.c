/* json.c — strict recursive-descent JSON parser with a depth limit. */
#include "kire/io.h"
#include "kire/json.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define JSON_MAX_DEPTH 64

typedef struct parser {
    const char *s, *end, *p;
    kire_error *err;
    int depth;
} parser;

static kire_status fail(parser *ps, const char *what)
{
    int line = 1, col = 1;
    for (const char *q = ps->s; q < ps->p && q < ps->end; q++) {
        if (*q == '\n') {
            line++;
            col = 1;
        } else {
            col++;
        }
    }
    return kire_error_set(ps->err, KIRE_ERR_FORMAT, "JSON line %d column %d: %s", line, col, what);
}

static void ws(parser *ps)
{
    while (ps->p < ps->end && (*ps->p == ' ' || *ps->p == '\t' || *ps->p == '\n' || *ps->p == '\r')) ps->p++;
}

static void free_node(kire_json *j)
{
    if (j->type == KIRE_JSON_ARRAY || j->type == KIRE_JSON_OBJECT) {
        for (size_t i = 0; i < j->n; i++) free_node(&j->child[i]);
        free(j->child);
    }
    free(j->string);
    free(j->key);
}

void kire_json_free(kire_json *j)
{
    if (!j) return;
    free_node(j);
    free(j);
}

static int hexv(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static kire_status parse_string(parser *ps, char **out)
{
    ps->p++; /* opening quote */
    const char *start = ps->p;
    size_t cap = 16, n = 0;
    char *buf = malloc(cap);
    if (!buf) return kire_error_set(ps->err, KIRE_ERR_NOMEM, "out of memory");
    (void)start;
    while (1) {
        if (ps->p >= ps->end) {
            free(buf);
            return fail(ps, "unterminated string");
        }
        unsigned char c = (unsigned char)*ps->p++;
        unsigned cp = c;
        if (c == '"') break;
        if (c < 0x20) {
            free(buf);
            return fail(ps, "control character in string");
        }
        if (c == '\\') {
            if (ps->p >= ps->end) {
                free(buf);
                return fail(ps, "unterminated escape");
            }
            char e = *ps->p++;
            switch (e) {
            case '"': cp = '"'; break;
            case '\\': cp = '\\'; break;
            case '/': cp = '/'; break;
            case 'b': cp = '\b'; break;
            case 'f': cp = '\f'; break;
            case 'n': cp = '\n'; break;
            case 'r': cp = '\r'; break;
            case 't': cp = '\t'; break;
            case 'u': {
                if (ps->end - ps->p < 4) {
                    free(buf);
                    return fail(ps, "bad \\u escape");
                }
                cp = 0;
                for (int i = 0; i < 4; i++) {
                    int h = hexv(ps->p[i]);
                    if (h < 0) {
                        free(buf);
                        return fail(ps, "bad \\u escape");
                    }
                    cp = cp * 16 + (unsigned)h;
                }
                ps->p += 4;
                if (cp >= 0xD800 && cp <= 0xDBFF && ps->end - ps->p >= 6 && ps->p[0] == '\\' && ps->p[1] == 'u') {
                    unsigned lo = 0;
                    int ok = 1;
                    for (int i = 0; i < 4; i++) {
                        int h = hexv(ps->p[2 + i]);
                        if (h < 0) ok = 0;
                        lo = lo * 16 + (unsigned)(h < 0 ? 0 : h);
                    }
                    if (ok && lo >= 0xDC00 && lo <= 0xDFFF) {
                        cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
                        ps->p += 6;
                    }
                }
                break;
            }
            default:
                free(buf);
                return fail(ps, "bad escape in string");
            }
        }
        /* Encode cp as UTF-8 (raw bytes >= 0x80 pass through). */
        unsigned char enc[4];
        int len = 1;
        if (c >= 0x80 && c != '\\') {
            enc[0] = c;
        } else if (cp < 0x80) {
            enc[0] = (unsigned char)cp;
        } else if (cp < 0x800) {
            enc[0] = (unsigned char)(0xC0 | (cp >> 6));
            enc[1] = (unsigned char)(0x80 | (cp & 0x3F));
            len = 2;
        } else if (cp < 0x10000) {
            enc[0] = (unsigned char)(0xE0 | (cp >> 12));
            enc[1] = (unsigned char)(0x80 | ((cp >> 6) & 0x3F));
            enc[2] = (unsigned char)(0x80 | (cp & 0x3F));
            len = 3;
        } else {
            enc[0] = (unsigned char)(0xF0 | (cp >> 18));
            enc[1] = (unsigned char)(0x80 | ((cp >> 12) & 0x3F));
            enc[2] = (unsigned char)(0x80 | ((cp >> 6) & 0x3F));
            enc[3] = (unsigned char)(0x80 | (cp & 0x3F));
            len = 4;
        }
        if (n + (size_t)len + 1 > cap) {
            cap *= 2;
            char *nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                return kire_error_set(ps->err, KIRE_ERR_NOMEM, "out of memory");
            }
            buf = nb;
        }
        memcpy(buf + n, enc, (size_t)len);
        n += (size_t)len;
    }
    buf[n] = '\0';
    *out = buf;
    return KIRE_OK;
}

static kire_status parse_value(parser *ps, kire_json *j);

static kire_status parse_container(parser *ps, kire_json *j, int is_obj)
{
    if (++ps->depth > JSON_MAX_DEPTH) return fail(ps, "nesting too deep");
    j->type = is_obj ? KIRE_JSON_OBJECT : KIRE_JSON_ARRAY;
    ps->p++;
    size_t cap = 0;
    ws(ps);
    char close = is_obj ? '}' : ']';
    if (ps->p < ps->end && *ps->p == close) {
        ps->p++;
        ps->depth--;
        return KIRE_OK;
    }
    while (1) {
        if (j->n == cap) {
            cap = cap ? cap * 2 : 4;
            kire_json *nc = realloc(j->child, cap * sizeof *nc);
            if (!nc) return kire_error_set(ps->err, KIRE_ERR_NOMEM, "out of memory");
            j->child = nc;
        }
        kire_json *c = &j->child[j->n];
        memset(c, 0, sizeof *c);
        j->n++;
        ws(ps);
        if (is_obj) {
            if (ps->p >= ps->end || *ps->p != '"') return fail(ps, "expected a member name");
            kire_status st = parse_string(ps, &c->key);
            if (st) return st;
            ws(ps);
            if (ps->p >= ps->end || *ps->p != ':') return fail(ps, "expected ':'");
            ps->p++;
            ws(ps);
        }
        kire_status st = parse_value(ps, c);
        if (st) return st;
        ws(ps);
        if (ps->p < ps->end && *ps->p == ',') {
            ps->p++;
            continue;
        }
        if (ps->p < ps->end && *ps->p == close) {
            ps->p++;
            break;
        }
        return fail(ps, is_obj ? "expected ',' or '}'" : "expected ',' or ']'");
    }
    ps->depth--;
    return KIRE_OK;
}

static kire_status parse_value(parser *ps, kire_json *j)
{
    ws(ps);
    if (ps->p >= ps->end) return fail(ps, "unexpected end of input");
    char c = *ps->p;
    if (c == '{') return parse_container(ps, j, 1);
    if (c == '[') return parse_container(ps, j, 0);
    if (c == '"') {
        j->type = KIRE_JSON_STRING;
        return parse_string(ps, &j->string);
    }
    size_t left = (size_t)(ps->end - ps->p);
    if (left >= 4 && !memcmp(ps->p, "null", 4)) {
        j->type = KIRE_JSON_NULL;
        ps->p += 4;
        return KIRE_OK;
    }
    if (left >= 4 && !memcmp(ps->p, "true", 4)) {
        j->type = KIRE_JSON_BOOL;
        j->number = 1;
        ps->p += 4;
        return KIRE_OK;
    }
    if (left >= 5 && !memcmp(ps->p, "false", 5)) {
        j->type = KIRE_JSON_BOOL;
        ps->p += 5;
        return KIRE_OK;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
        /* Validate the number grammar, then convert a bounded copy. */
        const char *q = ps->p;
        if (*q == '-') q++;
        if (q >= ps->end || *q < '0' || *q > '9') return fail(ps, "bad number");
        if (*q == '0') q++;
        else
            while (q < ps->end && *q >= '0' && *q <= '9') q++;
        if (q < ps->end && *q == '.') {
            q++;
            if (q >= ps->end || *q < '0' || *q > '9') return fail(ps, "bad number");
            while (q < ps->end && *q >= '0' && *q <= '9') q++;
        }
        if (q < ps->end && (*q == 'e' || *q == 'E')) {
            q++;
            if (q < ps->end && (*q == '+' || *q == '-')) q++;
            if (q >= ps->end || *q < '0' || *q > '9') return fail(ps, "bad number");
            while (q < ps->end && *q >= '0' && *q <= '9') q++;
        }
        char tmp[64];
        size_t n = (size_t)(q - ps->p);
        if (n >= sizeof tmp) return fail(ps, "number too long");
        memcpy(tmp, ps->p, n);
        tmp[n] = '\0';
        j->type = KIRE_JSON_NUMBER;
        j->number = strtod(tmp, NULL);
        ps->p = q;
        return KIRE_OK;
    }
    return fail(ps, "unexpected character");
}

kire_status kire_json_parse(const char *text, size_t len, kire_json **out, kire_error *err)
{
    *out = NULL;
    kire_json *j = calloc(1, sizeof *j);
    if (!j) return kire_error_set(err, KIRE_ERR_NOMEM, "out of memory");
    parser ps = {text, text + len, text, err, 0};
    kire_status st = parse_value(&ps, j);
    if (!st) {
        ws(&ps);
        if (ps.p != ps.end) st = fail(&ps, "trailing characters after the JSON value");
    }
    if (st) {
        kire_json_free(j);
        return st;
    }
    *out = j;
    return KIRE_OK;
}

kire_status kire_json_load(const char *path, kire_json **out, kire_error *err)
{
    *out = NULL;
    char *buf;
    size_t n;
    kire_status st = kire_file_read(path, (size_t)1 << 31, "JSON", &buf, &n, err);
    if (st) return st;
    st = kire_json_parse(buf, n, out, err);
    free(buf);
    if (st) kire_error_prefix(err, "%s", path);
    return st;
}

const kire_json *kire_json_get(const kire_json *obj, const char *key)
{
    if (!obj || obj->type != KIRE_JSON_OBJECT) return NULL;
    for (size_t i = 0; i < obj->n; i++)
        if (obj->child[i].key && strcmp(obj->child[i].key, key) == 0) return &obj->child[i];
    return NULL;
}

const kire_json *kire_json_at(const kire_json *arr, size_t i)
{
    if (!arr || (arr->type != KIRE_JSON_ARRAY && arr->type != KIRE_JSON_OBJECT) || i >= arr->n) return NULL;
    return &arr->child[i];
}

double kire_json_num(const kire_json *j, double dflt)
{
    return j && j->type == KIRE_JSON_NUMBER ? j->number : dflt;
}

/* The escape of one byte of a JSON string ("" when it is written as is). */
static void escape_byte(unsigned char c, char esc[8])
{
    if (c == '"' || c == '\\') snprintf(esc, 8, "\\%c", c);
    else if (c < 0x20) snprintf(esc, 8, "\\u%04x", c);
    else esc[0] = '\0';
}

size_t kire_json_quote(const char *s, char *out, size_t cap)
{
    size_t n = 0;
#define PUT(ch)                          \
    do {                                 \
        if (n + 1 < cap) out[n] = (ch);  \
        n++;                             \
    } while (0)
    PUT('"');
    for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
        char esc[8];
        escape_byte(*c, esc);
        if (!esc[0]) PUT((char)*c);
        for (const char *e = esc; *e; e++) PUT(*e);
    }
    PUT('"');
#undef PUT
    if (cap) out[n < cap ? n : cap - 1] = '\0';
    return n;
}

void kire_json_write_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (const unsigned char *c = (const unsigned char *)s; *c; c++) {
        char esc[8];
        escape_byte(*c, esc);
        if (esc[0]) fputs(esc, f);
        else fputc(*c, f);
    }
    fputc('"', f);
}
