/* sjis.c — Shift-JIS (CP932) names for VMD and PMD, through glibc's iconv. */
#include "kire/mmd.h"

#include <errno.h>
#include <iconv.h>
#include <string.h>

/* Converts n bytes of in from one encoding to another into out[cap]; *len
 * receives the bytes written. Returns 0, or E2BIG / EILSEQ / EINVAL. */
static int convert(const char *to, const char *from, const char *in, size_t n, char *out, size_t cap, size_t *len)
{
    iconv_t cd = iconv_open(to, from);
    if (cd == (iconv_t)-1) return EINVAL;
    char *ip = (char *)in, *op = out;
    size_t il = n, ol = cap;
    int rc = 0;
    if (iconv(cd, &ip, &il, &op, &ol) == (size_t)-1) rc = errno;
    else if (iconv(cd, NULL, NULL, &op, &ol) == (size_t)-1) rc = errno;
    iconv_close(cd);
    *len = (size_t)(op - out);
    return rc;
}

kire_status kire_sjis_encode(const char *utf8, unsigned char *out, size_t cap, size_t *len, kire_error *err)
{
    int rc = convert("CP932", "UTF-8", utf8, strlen(utf8), (char *)out, cap, len);
    if (rc == E2BIG)
        return kire_error_set(err, KIRE_ERR_ARG, "the name '%s' is longer than the %zu bytes MMD keeps: rename it", utf8, cap);
    if (rc) return kire_error_set(err, KIRE_ERR_ARG, "the name '%s' has characters Shift-JIS cannot write", utf8);
    return KIRE_OK;
}

kire_status kire_sjis_decode(const unsigned char *sjis, size_t n, char *out, size_t cap, kire_error *err)
{
    size_t used = 0;
    while (used < n && sjis[used]) used++;
    size_t len = 0;
    int rc = cap > 0 ? convert("UTF-8", "CP932", (const char *)sjis, used, out, cap - 1, &len) : E2BIG;
    if (rc == EILSEQ || rc == EINVAL) {
        /* A name cut inside a double-byte character (old writers) or not CP932:
         * keep what converts, drop the rest. */
        while (used > 0 && rc && rc != E2BIG) {
            used--;
            rc = convert("UTF-8", "CP932", (const char *)sjis, used, out, cap - 1, &len);
        }
    }
    if (rc) return kire_error_set(err, KIRE_ERR_FORMAT, "a Shift-JIS name does not convert to UTF-8");
    out[len] = '\0';
    return KIRE_OK;
}
