/* The glide FMU's variables by value reference, shared by the FMI 2 and FMI 3 APIs (fmi2_glide.c,
 * fmi3_glide.c): getters and setters of the Real (Float64) and Boolean variables and of the continuous
 * states. The value references come from glide_model.h (VR_<name>: the same for every species, one header per FMI
 * version); FMI 3 adds VR_time and the event indicators. C99; every function is static and works on one
 * instance's glide_state.
 */
#ifndef GLIDE_VALUES_H
#define GLIDE_VALUES_H

#include "glide_tables.h"

/* a Real variable's value: 1, or 0 for an unknown value reference */
static int glide_get_real(const glide_state *s, unsigned vr, double *out)
{
    glide_outputs o;
    double f[GLIDE_N];
    char scratch[256];
    switch (vr) {
#ifdef VR_time
    case VR_time: *out = s->time; return 1;
    case VR_ground_indicator: case VR_alpha_above_min: case VR_alpha_below_max: {
        double e[3];
        glide_event_indicators(s, e);
        *out = e[vr == VR_ground_indicator ? 0 : vr == VR_alpha_above_min ? 1 : 2];
        return 1;
    }
#endif
    case VR_pitch: *out = s->pitch; return 1;
    case VR_mass: *out = s->mass; return 1;
    case VR_area: *out = s->area; return 1;
    case VR_chord: *out = s->chord; return 1;
    case VR_rho: *out = s->rho; return 1;
    case VR_g: *out = s->g; return 1;
    case VR_x0: *out = s->x0; return 1;
    case VR_z0: *out = s->z0; return 1;
    case VR_vx0: *out = s->vx0; return 1;
    case VR_vz0: *out = s->vz0; return 1;
    case VR_x: *out = s->x; return 1;
    case VR_z: *out = s->z; return 1;
    case VR_vx: *out = s->vx; return 1;
    case VR_vz: *out = s->vz; return 1;
    case VR_landing_time: *out = s->landing_time; return 1;
    case VR_der_x: case VR_der_z: case VR_der_vx: case VR_der_vz:
        /* NaN when the parameters or the input are invalid (the reason is logged by the step or derivatives) */
        if (glide_derivatives(s, f, scratch, sizeof scratch)) f[0] = f[1] = f[2] = f[3] = NAN;
        *out = f[vr == VR_der_x ? 0 : vr == VR_der_z ? 1 : vr == VR_der_vx ? 2 : 3];
        return 1;
    default: break;
    }
    glide_outputs_of(s, &o);
    switch (vr) {
    case VR_v: *out = o.v; return 1;
    case VR_gamma: *out = o.gamma; return 1;
    case VR_alpha: *out = o.alpha; return 1;
    case VR_ax: *out = o.ax; return 1;
    case VR_az: *out = o.az; return 1;
    case VR_lift: *out = o.lift; return 1;
    case VR_drag: *out = o.drag; return 1;
    case VR_cl: *out = o.cl; return 1;
    case VR_cd: *out = o.cd; return 1;
    default: return 0;
    }
}

/* set a Real input or parameter: NULL, or why it cannot be set (before_start: initialization has not ended) */
static const char *glide_set_real(glide_state *s, unsigned vr, double v, int before_start)
{
    switch (vr) {
    case VR_pitch: s->pitch = v; return NULL;
    case VR_mass: s->mass = v; return NULL;
    case VR_area: s->area = v; return NULL;
    case VR_chord: s->chord = v; return NULL;
    case VR_rho: s->rho = v; return NULL;
    case VR_g: s->g = v; return NULL;
    case VR_x0: case VR_z0: case VR_vx0: case VR_vz0:
        if (!before_start)
            return "the initial values x0, z0, vx0, vz0 are fixed parameters: set them before initialization ends";
        if (vr == VR_x0) s->x0 = v; else if (vr == VR_z0) s->z0 = v; else if (vr == VR_vx0) s->vx0 = v; else s->vz0 = v;
        glide_reset_state(s);
        return NULL;
    default:
        return "not a settable Real (inputs and parameters are)";
    }
}

/* a Boolean variable's value (0 or 1): 1, or 0 for an unknown value reference */
static int glide_get_boolean(const glide_state *s, unsigned vr, int *out)
{
    glide_outputs o;
    switch (vr) {
    case VR_rescaled: *out = s->rescaled != 0; return 1;
    case VR_strict: *out = s->strict != 0; return 1;
    case VR_landed: *out = s->landed != 0; return 1;
    case VR_in_range: glide_outputs_of(s, &o); *out = o.in_range != 0; return 1;
    default: return 0;
    }
}

static const char *glide_set_boolean(glide_state *s, unsigned vr, int v, int before_start)
{
    if (vr == VR_strict) { s->strict = v != 0; return NULL; }
    if (vr == VR_rescaled && before_start) { s->rescaled = v != 0; return NULL; }
    return "not a settable Boolean now (rescaled is fixed after initialization; strict is tunable)";
}

/* model exchange: the master sets the continuous states (x, z, vx, vz); a landed glider stays put */
static void glide_set_states(glide_state *s, const double *x)
{
    if (s->landed) return;
    s->x = x[0]; s->z = x[1]; s->vx = x[2]; s->vz = x[3];
}

static void glide_get_states(const glide_state *s, double *x)
{
    x[0] = s->x; x[1] = s->z; x[2] = s->vx; x[3] = s->vz;
}

/* --- FMU states: signed, so that a state of another FMU is refused -------------------------------------
 * An FMU state (fmi2_glide.c, fmi3_glide.c: glide_snapshot) begins with this FMU's GUID / instantiation
 * token (the hash of its tables file, which names the species' tables and the binary's build; glide_tables.h),
 * NUL-padded to GLIDE_TOKEN_SIZE bytes.
 * Serialized, it is: an 8-byte magic (per FMI version), the token again, the snapshot's size and an FNV-1a
 * 64 checksum of it (8 bytes each, little-endian), then the snapshot's bytes. */
#define GLIDE_TOKEN_SIZE 48
#define GLIDE_STATE_HEADER (8 + GLIDE_TOKEN_SIZE + 8 + 8)

typedef char glide_token_fits[GLIDE_TOKEN_TEXT <= GLIDE_TOKEN_SIZE ? 1 : -1];

/* the token `mine` (a NUL-terminated UUID), NUL-padded, into out */
static void glide_token(char *out, const char *mine)
{
    memset(out, 0, GLIDE_TOKEN_SIZE);
    memcpy(out, mine, strlen(mine) + 1);
}

/* 1 when the GLIDE_TOKEN_SIZE bytes at t are the token `mine` */
static int glide_token_is_mine(const char *t, const char *mine)
{
    char padded[GLIDE_TOKEN_SIZE];
    glide_token(padded, mine);
    return memcmp(t, padded, GLIDE_TOKEN_SIZE) == 0;
}

/* the token at t as text when it looks like one (a NUL-terminated UUID), else "an unknown token" */
static const char *glide_token_text(const char *t)
{
    size_t i;
    for (i = 0; i < GLIDE_TOKEN_SIZE && t[i]; i++) {
        char ch = t[i];
        if (!((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f') || (ch >= 'A' && ch <= 'F') || ch == '-'))
            return "an unknown token";
    }
    return (i > 0 && i < GLIDE_TOKEN_SIZE) ? t : "an unknown token";
}

static unsigned long long glide_fnv1a(const unsigned char *p, size_t n)
{
    unsigned long long h = 14695981039346656037ULL;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ULL; }
    return h;
}

static void glide_put_u64(unsigned char *p, unsigned long long v)
{
    int i;
    for (i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static unsigned long long glide_get_u64(const unsigned char *p)
{
    unsigned long long v = 0;
    int i;
    for (i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

/* serialize the snapshot (n bytes, beginning with the token mine) into out (GLIDE_STATE_HEADER + n bytes) */
static void glide_state_write(unsigned char *out, const char *magic, const char *mine, const void *snapshot, size_t n)
{
    memcpy(out, magic, 8);
    glide_token((char *)out + 8, mine);
    glide_put_u64(out + 8 + GLIDE_TOKEN_SIZE, (unsigned long long)n);
    glide_put_u64(out + 16 + GLIDE_TOKEN_SIZE, glide_fnv1a((const unsigned char *)snapshot, n));
    memcpy(out + GLIDE_STATE_HEADER, snapshot, n);
}

/* 0 when in (size bytes) is a serialized snapshot of n bytes of the FMU whose token is mine, else 1 with the reason
 * in msg */
static int glide_state_check(const unsigned char *in, size_t size, const char *magic, const char *mine, size_t n,
                             char *msg, size_t msize)
{
    unsigned long long declared;
    if (!in || size < GLIDE_STATE_HEADER) {
        snprintf(msg, msize, "the serialized FMU state has %lu bytes, too few for a state of this FMU (%lu): "
                 "truncated, or not a glide FMU state", (unsigned long)size, (unsigned long)(GLIDE_STATE_HEADER + n));
        return 1;
    }
    if (memcmp(in, magic, 8) != 0) {
        snprintf(msg, msize, "the serialized FMU state was not written by a glide native FMU of this FMI version "
                 "(garbage, or another FMU's)");
        return 1;
    }
    if (!glide_token_is_mine((const char *)in + 8, mine)) {
        char token[GLIDE_TOKEN_SIZE + 1];
        memcpy(token, in + 8, GLIDE_TOKEN_SIZE);
        token[GLIDE_TOKEN_SIZE] = '\0';
        snprintf(msg, msize, "the serialized FMU state was written by another FMU (%s), not by this one (%s): another "
                 "species or build", glide_token_text(token), mine);
        return 1;
    }
    declared = glide_get_u64(in + 8 + GLIDE_TOKEN_SIZE);
    if (declared != (unsigned long long)n || size != GLIDE_STATE_HEADER + n) {
        snprintf(msg, msize, "the serialized FMU state has %lu bytes where this FMU's have %lu (its header says a "
                 "state of %lu): truncated or altered", (unsigned long)size, (unsigned long)(GLIDE_STATE_HEADER + n),
                 (unsigned long)declared);
        return 1;
    }
    if (glide_get_u64(in + 16 + GLIDE_TOKEN_SIZE) != glide_fnv1a(in + GLIDE_STATE_HEADER, n)) {
        snprintf(msg, msize, "the serialized FMU state does not match its checksum: altered");
        return 1;
    }
    if (!glide_token_is_mine((const char *)in + GLIDE_STATE_HEADER, mine)) {
        snprintf(msg, msize, "the serialized FMU state holds the state of another FMU");
        return 1;
    }
    return 0;
}

#endif
