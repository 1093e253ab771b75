/* The species' tables of a native FMU, read at instantiation from the FMU's resources (resources/glide_tables.bin)
 * and checked as untrusted input before any number of them is used: one binary serves every species.
 *
 * The file (written by glidecore/fmu/native.py: tables_file; every integer and double little-endian, the doubles
 * IEEE 754 binary64, so the C tables are the Python tables bit for bit):
 *
 *   offset  size  field
 *        0     8  magic "GLIDETBL"
 *        8     4  format version (GLIDE_TABLES_FORMAT)
 *       12     4  FMI version (2 or 3: the binary's)
 *       16    16  binary id: 16 hex digits, the hash of the C sources this binary was built from (GLIDE_BINARY_ID)
 *       32    16  lift_n, lift_k, drag_n, drag_k (pieces 1..GLIDE_MAX_PIECES, coefficients 1..GLIDE_MAX_K)
 *       48    16  has_physical, rescaled, strict (each 0 or 1), 0
 *       64    16  alpha_min, alpha_max (rad; -inf / +inf when unbounded; alpha_min < alpha_max)
 *       80    72  the defaults: mass, area, chord, rho, g, x0, z0, vx0, vz0 (finite)
 *      152   ...  lift breaks (lift_n + 1, finite, strictly increasing), lift coefficients (lift_n * lift_k,
 *                 finite, row by row), drag breaks, drag coefficients: the file ends there
 *
 * The checks, in this order, each refusal a message (the FMU's instantiation then fails: FMI 2 fmi2Instantiate
 * returns NULL, FMI 3 the instantiate functions; the message goes to the logger): the resource location is a
 * local file URI (FMI 2) or path (FMI 3); the file exists and is at most GLIDE_TABLES_MAX_BYTES bytes; the SHA-256
 * of its bytes, as a UUID (its first 16 bytes, 8-4-4-4-12 lowercase hex digits), is the GUID (FMI 2) or
 * instantiation token (FMI 3) the master passes from the modelDescription: so a table that was altered, or
 * another species' file, is refused, as a modelDescription of another build is; then the header (magic, format,
 * FMI version, binary id), every count against its bound, the file's size against the size the counts give,
 * and every number against its rule above. C99, libc and libm only.
 */
#ifndef GLIDE_TABLES_H
#define GLIDE_TABLES_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "glide_core.h"

#define GLIDE_TABLES_FILE "glide_tables.bin"
#define GLIDE_TABLES_FORMAT 1
#define GLIDE_TABLES_HEADER 152
#define GLIDE_MAX_PIECES 4096
/* the largest file the counts allow is 152 + 8 * 2 * (4097 + 4096 * 64) bytes, about 4.3 MB */
#define GLIDE_TABLES_MAX_BYTES (8L * 1024L * 1024L)
#define GLIDE_TOKEN_TEXT 37 /* a UUID and its NUL */

/* --- SHA-256 (FIPS 180-4) ----------------------------------------------------------------------------------- */
typedef struct { unsigned long h[8]; unsigned char block[64]; size_t used; unsigned long long bits; } glide_sha256;

static const unsigned long GLIDE_SHA_K[64] = {
    0x428a2f98UL, 0x71374491UL, 0xb5c0fbcfUL, 0xe9b5dba5UL, 0x3956c25bUL, 0x59f111f1UL, 0x923f82a4UL, 0xab1c5ed5UL,
    0xd807aa98UL, 0x12835b01UL, 0x243185beUL, 0x550c7dc3UL, 0x72be5d74UL, 0x80deb1feUL, 0x9bdc06a7UL, 0xc19bf174UL,
    0xe49b69c1UL, 0xefbe4786UL, 0x0fc19dc6UL, 0x240ca1ccUL, 0x2de92c6fUL, 0x4a7484aaUL, 0x5cb0a9dcUL, 0x76f988daUL,
    0x983e5152UL, 0xa831c66dUL, 0xb00327c8UL, 0xbf597fc7UL, 0xc6e00bf3UL, 0xd5a79147UL, 0x06ca6351UL, 0x14292967UL,
    0x27b70a85UL, 0x2e1b2138UL, 0x4d2c6dfcUL, 0x53380d13UL, 0x650a7354UL, 0x766a0abbUL, 0x81c2c92eUL, 0x92722c85UL,
    0xa2bfe8a1UL, 0xa81a664bUL, 0xc24b8b70UL, 0xc76c51a3UL, 0xd192e819UL, 0xd6990624UL, 0xf40e3585UL, 0x106aa070UL,
    0x19a4c116UL, 0x1e376c08UL, 0x2748774cUL, 0x34b0bcb5UL, 0x391c0cb3UL, 0x4ed8aa4aUL, 0x5b9cca4fUL, 0x682e6ff3UL,
    0x748f82eeUL, 0x78a5636fUL, 0x84c87814UL, 0x8cc70208UL, 0x90befffaUL, 0xa4506cebUL, 0xbef9a3f7UL, 0xc67178f2UL};

#define GLIDE_ROTR(x, n) ((((x) >> (n)) | ((x) << (32 - (n)))) & 0xffffffffUL)

static void glide_sha256_block(glide_sha256 *c, const unsigned char *p)
{
    unsigned long w[64], a, b, d, e, f, g, h, cc, t1, t2;
    int i;
    for (i = 0; i < 16; i++)
        w[i] = ((unsigned long)p[4 * i] << 24) | ((unsigned long)p[4 * i + 1] << 16) | ((unsigned long)p[4 * i + 2] << 8)
             | (unsigned long)p[4 * i + 3];
    for (i = 16; i < 64; i++) {
        unsigned long s0 = GLIDE_ROTR(w[i - 15], 7) ^ GLIDE_ROTR(w[i - 15], 18) ^ (w[i - 15] >> 3);
        unsigned long s1 = GLIDE_ROTR(w[i - 2], 17) ^ GLIDE_ROTR(w[i - 2], 19) ^ (w[i - 2] >> 10);
        w[i] = (w[i - 16] + s0 + w[i - 7] + s1) & 0xffffffffUL;
    }
    a = c->h[0]; b = c->h[1]; cc = c->h[2]; d = c->h[3]; e = c->h[4]; f = c->h[5]; g = c->h[6]; h = c->h[7];
    for (i = 0; i < 64; i++) {
        t1 = (h + (GLIDE_ROTR(e, 6) ^ GLIDE_ROTR(e, 11) ^ GLIDE_ROTR(e, 25)) + ((e & f) ^ (~e & g)) + GLIDE_SHA_K[i]
              + w[i]) & 0xffffffffUL;
        t2 = ((GLIDE_ROTR(a, 2) ^ GLIDE_ROTR(a, 13) ^ GLIDE_ROTR(a, 22)) + ((a & b) ^ (a & cc) ^ (b & cc)))
             & 0xffffffffUL;
        h = g; g = f; f = e; e = (d + t1) & 0xffffffffUL; d = cc; cc = b; b = a; a = (t1 + t2) & 0xffffffffUL;
    }
    c->h[0] = (c->h[0] + a) & 0xffffffffUL; c->h[1] = (c->h[1] + b) & 0xffffffffUL;
    c->h[2] = (c->h[2] + cc) & 0xffffffffUL; c->h[3] = (c->h[3] + d) & 0xffffffffUL;
    c->h[4] = (c->h[4] + e) & 0xffffffffUL; c->h[5] = (c->h[5] + f) & 0xffffffffUL;
    c->h[6] = (c->h[6] + g) & 0xffffffffUL; c->h[7] = (c->h[7] + h) & 0xffffffffUL;
}

/* the SHA-256 of n bytes at p into out (32 bytes) */
static void glide_sha256_of(const unsigned char *p, size_t n, unsigned char out[32])
{
    static const unsigned long init[8] = {0x6a09e667UL, 0xbb67ae85UL, 0x3c6ef372UL, 0xa54ff53aUL, 0x510e527fUL,
                                          0x9b05688cUL, 0x1f83d9abUL, 0x5be0cd19UL};
    glide_sha256 c;
    size_t i;
    memcpy(c.h, init, sizeof init);
    c.bits = (unsigned long long)n * 8ULL;
    for (i = 0; i + 64 <= n; i += 64) glide_sha256_block(&c, p + i);
    c.used = n - i;
    memset(c.block, 0, sizeof c.block);
    memcpy(c.block, p + i, c.used);
    c.block[c.used] = 0x80;
    if (c.used >= 56) { glide_sha256_block(&c, c.block); memset(c.block, 0, sizeof c.block); }
    for (i = 0; i < 8; i++) c.block[63 - i] = (unsigned char)(c.bits >> (8 * i));
    glide_sha256_block(&c, c.block);
    for (i = 0; i < 8; i++) {
        out[4 * i] = (unsigned char)(c.h[i] >> 24); out[4 * i + 1] = (unsigned char)(c.h[i] >> 16);
        out[4 * i + 2] = (unsigned char)(c.h[i] >> 8); out[4 * i + 3] = (unsigned char)c.h[i];
    }
}

/* the token of a tables file: its SHA-256's first 16 bytes as a UUID (8-4-4-4-12 lowercase hex digits) */
static void glide_token_of(const unsigned char *p, size_t n, char out[GLIDE_TOKEN_TEXT])
{
    static const char hex[] = "0123456789abcdef";
    unsigned char d[32];
    int i, j = 0;
    glide_sha256_of(p, n, d);
    for (i = 0; i < 16; i++) {
        if (i == 4 || i == 6 || i == 8 || i == 10) out[j++] = '-';
        out[j++] = hex[d[i] >> 4];
        out[j++] = hex[d[i] & 15];
    }
    out[j] = '\0';
}

/* --- the file ----------------------------------------------------------------------------------------------- */
/* the tables read from a file: the data (owned, freed by glide_tables_free) and the token of the file */
typedef struct {
    glide_tables t;
    double *data;
    char token[GLIDE_TOKEN_TEXT];
} glide_loaded_tables;

static void glide_tables_free(glide_loaded_tables *l)
{
    free(l->data);
    l->data = NULL;
}

static unsigned long glide_le32(const unsigned char *p)
{
    return (unsigned long)p[0] | ((unsigned long)p[1] << 8) | ((unsigned long)p[2] << 16) | ((unsigned long)p[3] << 24);
}

static double glide_le_double(const unsigned char *p)
{
    unsigned long long v = 0;
    double d;
    int i;
    for (i = 7; i >= 0; i--) v = (v << 8) | p[i];
    memcpy(&d, &v, sizeof d);
    return d;
}

static int glide_hexval(char ch)
{
    return ch >= '0' && ch <= '9' ? ch - '0' : ch >= 'a' && ch <= 'f' ? ch - 'a' + 10
         : ch >= 'A' && ch <= 'F' ? ch - 'A' + 10 : -1;
}

/* the path of the tables file from the resource location into out: FMI 2 a URI (file:///path, file:/path or
 * file://localhost/path; %XX decoded), FMI 3 a path (uri 0); 1 with the reason in msg when it is none */
static int glide_tables_path(const char *location, int uri, char *out, size_t size, char *msg, size_t msize)
{
    const char *p = location;
    size_t j = 0, n;
    if (!location || !location[0]) {
        snprintf(msg, msize, "no resource location given: the glide FMU reads its tables from resources/"
                 GLIDE_TABLES_FILE);
        return 1;
    }
    if (uri) {
        if (strncmp(p, "file:", 5) != 0 && strncmp(p, "FILE:", 5) != 0) {
            snprintf(msg, msize, "the resource location %.200s is not a file: URI (the tables must be a local file)",
                     location);
            return 1;
        }
        p += 5;
        if (p[0] == '/' && p[1] == '/') {  /* an authority: empty or localhost */
            p += 2;
            if (strncmp(p, "localhost/", 10) == 0) p += 9;
            else if (p[0] != '/') {
                snprintf(msg, msize, "the resource location %.200s names a host: the tables must be a local file",
                         location);
                return 1;
            }
        }
        if (p[0] != '/') {
            snprintf(msg, msize, "the resource location %.200s is not an absolute file: URI", location);
            return 1;
        }
#ifdef _WIN32
        /* file:///C:/... on Windows: the path begins at the drive letter (on POSIX /x:/ is a folder name) */
        if (p[1] && p[2] == ':') p++;
#endif
    }
    for (; *p; p++) {
        char ch = *p;
        if (uri && ch == '%') {
            int hi = glide_hexval(p[1]), lo = hi < 0 ? -1 : glide_hexval(p[2]);
            if (hi < 0 || lo < 0 || (hi == 0 && lo == 0)) {
                snprintf(msg, msize, "the resource location %.200s has a bad %%-escape", location);
                return 1;
            }
            ch = (char)(hi * 16 + lo);
            p += 2;
        }
        if (j + 1 >= size) {
            snprintf(msg, msize, "the resource location is longer than %lu characters", (unsigned long)size);
            return 1;
        }
        out[j++] = ch;
    }
    n = sizeof GLIDE_TABLES_FILE;
    if (j > 0 && out[j - 1] != '/' && out[j - 1] != '\\') {
        if (j + 1 >= size) { snprintf(msg, msize, "the resource location is too long"); return 1; }
        out[j++] = '/';
    }
    if (j + n > size) { snprintf(msg, msize, "the resource location is too long"); return 1; }
    memcpy(out + j, GLIDE_TABLES_FILE, n);
    return 0;
}

/* read the whole file (at most GLIDE_TABLES_MAX_BYTES) into *buf (owned by the caller); 1 with the reason */
static int glide_read_file(const char *path, unsigned char **buf, size_t *len, char *msg, size_t msize)
{
    FILE *f = fopen(path, "rb");
    unsigned char *b;
    size_t n = 0, cap = 65536, got;
    *buf = NULL;
    *len = 0;
    if (!f) {
        snprintf(msg, msize, "the tables file %.300s cannot be opened (missing from the FMU's resources?)", path);
        return 1;
    }
    b = (unsigned char *)malloc(cap);
    if (!b) { fclose(f); snprintf(msg, msize, "out of memory reading the tables"); return 1; }
    for (;;) {
        if (n == cap) {
            unsigned char *nb;
            if (cap > (size_t)GLIDE_TABLES_MAX_BYTES) break;
            nb = (unsigned char *)realloc(b, cap * 2);
            if (!nb) { free(b); fclose(f); snprintf(msg, msize, "out of memory reading the tables"); return 1; }
            b = nb;
            cap *= 2;
        }
        got = fread(b + n, 1, cap - n, f);
        n += got;
        if (got == 0) break;
        if (n > (size_t)GLIDE_TABLES_MAX_BYTES) break;
    }
    if (ferror(f)) {
        free(b); fclose(f);
        snprintf(msg, msize, "the tables file %.300s cannot be read", path);
        return 1;
    }
    fclose(f);
    if (n > (size_t)GLIDE_TABLES_MAX_BYTES) {
        free(b);
        snprintf(msg, msize, "the tables file %.300s has more than %ld bytes: not a glide tables file", path,
                 GLIDE_TABLES_MAX_BYTES);
        return 1;
    }
    *buf = b;
    *len = n;
    return 0;
}

static int glide_finite_all(const double *v, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) if (!(v[i] > -HUGE_VAL && v[i] < HUGE_VAL)) return 0;
    return 1;
}

static int glide_increasing(const double *v, size_t n)
{
    size_t i;
    for (i = 1; i < n; i++) if (!(v[i - 1] < v[i])) return 0;
    return 1;
}

/* the tables from the n bytes at p (already matched to the token): 0, or 1 with the reason in msg */
static int glide_tables_parse(const unsigned char *p, size_t n, int fmi, glide_loaded_tables *l, char *msg,
                              size_t msize)
{
    unsigned long counts[4], flags[4];
    size_t need, m, i, sizes[4], off[4];
    double head[11];
    if (n < GLIDE_TABLES_HEADER) {
        snprintf(msg, msize, "the tables file has %lu bytes, fewer than its %d-byte header: truncated",
                 (unsigned long)n, GLIDE_TABLES_HEADER);
        return 1;
    }
    if (memcmp(p, "GLIDETBL", 8) != 0) { snprintf(msg, msize, "the tables file does not begin with GLIDETBL"); return 1; }
    if (glide_le32(p + 8) != GLIDE_TABLES_FORMAT) {
        snprintf(msg, msize, "the tables file has format %lu; this binary reads format %d (a different glide?)",
                 glide_le32(p + 8), GLIDE_TABLES_FORMAT);
        return 1;
    }
    if (glide_le32(p + 12) != (unsigned long)fmi) {
        snprintf(msg, msize, "the tables file is for FMI %lu, this binary is FMI %d", glide_le32(p + 12), fmi);
        return 1;
    }
    if (memcmp(p + 16, GLIDE_BINARY_ID, 16) != 0) {
        snprintf(msg, msize, "the tables file was made for another build of the glide binary (this one is "
                 GLIDE_BINARY_ID ")");
        return 1;
    }
    for (i = 0; i < 4; i++) { counts[i] = glide_le32(p + 32 + 4 * i); flags[i] = glide_le32(p + 48 + 4 * i); }
    for (i = 0; i < 4; i++) {
        unsigned long bound = (i % 2) ? GLIDE_MAX_K : GLIDE_MAX_PIECES;
        if (counts[i] < 1 || counts[i] > bound) {
            static const char *names[4] = {"lift pieces", "lift coefficients per piece", "drag pieces",
                                           "drag coefficients per piece"};
            snprintf(msg, msize, "the tables file says %lu %s: must be 1 to %lu", counts[i], names[i], bound);
            return 1;
        }
    }
    if (flags[0] > 1 || flags[1] > 1 || flags[2] > 1 || flags[3] != 0) {
        snprintf(msg, msize, "the tables file's flags (has_physical, rescaled, strict) must be 0 or 1");
        return 1;
    }
    /* the counts are bounded, so none of these overflows */
    sizes[0] = (size_t)counts[0] + 1; sizes[1] = (size_t)counts[0] * counts[1];
    sizes[2] = (size_t)counts[2] + 1; sizes[3] = (size_t)counts[2] * counts[3];
    m = sizes[0] + sizes[1] + sizes[2] + sizes[3];
    need = GLIDE_TABLES_HEADER + 8 * m;
    if (n != need) {
        snprintf(msg, msize, "the tables file has %lu bytes where its counts need %lu: %s", (unsigned long)n,
                 (unsigned long)need, n < need ? "truncated" : "extra bytes at its end");
        return 1;
    }
    for (i = 0; i < 11; i++) head[i] = glide_le_double(p + 64 + 8 * i);
    if (!(head[0] < head[1]) || head[0] != head[0] || head[1] != head[1] || head[0] == HUGE_VAL
        || head[1] == -HUGE_VAL) {
        snprintf(msg, msize, "the tables file's data range [%g, %g] rad is not a range", head[0], head[1]);
        return 1;
    }
    if (!glide_finite_all(head + 2, 9)) {
        snprintf(msg, msize, "the tables file's defaults (mass ... vz0) must be finite");
        return 1;
    }
    l->data = (double *)malloc(8 * m);
    if (!l->data) { snprintf(msg, msize, "out of memory for the tables"); return 1; }
    for (i = 0; i < m; i++) l->data[i] = glide_le_double(p + GLIDE_TABLES_HEADER + 8 * i);
    off[0] = 0; off[1] = sizes[0]; off[2] = off[1] + sizes[1]; off[3] = off[2] + sizes[2];
    for (i = 0; i < 4; i++) {
        static const char *what[4] = {"lift breakpoints", "lift coefficients", "drag breakpoints",
                                      "drag coefficients"};
        if (!glide_finite_all(l->data + off[i], sizes[i]) || ((i % 2) == 0 && !glide_increasing(l->data + off[i],
                                                                                                 sizes[i]))) {
            snprintf(msg, msize, "the tables file's %s must be finite%s", what[i],
                     (i % 2) == 0 ? " and strictly increasing" : "");
            glide_tables_free(l);
            return 1;
        }
    }
    l->t.lift_n = (int)counts[0]; l->t.lift_k = (int)counts[1]; l->t.drag_n = (int)counts[2]; l->t.drag_k = (int)counts[3];
    l->t.lift_breaks = l->data + off[0]; l->t.lift_coeffs = l->data + off[1];
    l->t.drag_breaks = l->data + off[2]; l->t.drag_coeffs = l->data + off[3];
    l->t.alpha_min = head[0]; l->t.alpha_max = head[1];
    l->t.has_physical = (int)flags[0]; l->t.def_rescaled = (int)flags[1]; l->t.def_strict = (int)flags[2];
    l->t.def_mass = head[2]; l->t.def_area = head[3]; l->t.def_chord = head[4]; l->t.def_rho = head[5];
    l->t.def_g = head[6]; l->t.def_x0 = head[7]; l->t.def_z0 = head[8]; l->t.def_vx0 = head[9]; l->t.def_vz0 = head[10];
    return 0;
}

/* load the tables of the FMU at the resource location (uri: FMI 2's URI, else FMI 3's path), refusing them unless
 * their token is `token` (the modelDescription's GUID / instantiation token): 0, or 1 with the reason in msg */
static int glide_tables_load(const char *location, int uri, const char *token, int fmi, glide_loaded_tables *l,
                             char *msg, size_t msize)
{
    char path[4200];
    unsigned char *buf;
    size_t n;
    int r;
    memset(l, 0, sizeof *l);
    if (glide_tables_path(location, uri, path, sizeof path, msg, msize)) return 1;
    if (glide_read_file(path, &buf, &n, msg, msize)) return 1;
    glide_token_of(buf, n, l->token);
    if (!token || strcmp(token, l->token) != 0) {
        snprintf(msg, msize, "the %s %.100s does not match the tables in the FMU's resources (their SHA-256 gives "
                 "%s): the tables or the modelDescription were altered, or they come from different builds",
                 fmi == 2 ? "GUID" : "instantiation token", token ? token : "(none)", l->token);
        free(buf);
        return 1;
    }
    r = glide_tables_parse(buf, n, fmi, l, msg, msize);
    free(buf);
    return r;
}

#endif
