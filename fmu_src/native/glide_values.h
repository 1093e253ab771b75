/* The glide FMU's variables by value reference, shared by the FMI 2 and FMI 3 APIs (fmi2_glide.c,
 * fmi3_glide.c): getters and setters of the Real (Float64) and Boolean variables and of the continuous
 * states. The value references come from glide_model.h (VR_<name>); FMI 3 adds VR_time and the event
 * indicators. C99; every function is static and works on one instance's glide_state.
 */
#ifndef GLIDE_VALUES_H
#define GLIDE_VALUES_H

#include "glide_core.h"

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

#endif
