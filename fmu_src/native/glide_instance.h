/* One glide FMU instance, shared by the FMI 2 and FMI 3 APIs (fmi2_glide.c, fmi3_glide.c): the instance and its
 * modes, logging and refusals, the variables by value reference, initialization, steps and events, and the FMU
 * states (token, size, checksum). The API files keep their signatures and the glue to these functions. An instance
 * owns the species' tables, read from the FMU's resources when it is made (glide_tables.h); its state points at
 * them.
 *
 * The including file names its API's types and constants before the #include:
 *   typedefs  glide_status (fmi<n>Status), glide_vr (fmi<n>ValueReference), glide_boolean (fmi<n>Boolean) and
 *             glide_api (the API's members of an instance: its callbacks);
 *   macros    GLIDE_API ("fmi2" or "fmi3": the prefix of the call names in messages), GLIDE_OK, GLIDE_WARNING,
 *             GLIDE_ERROR, GLIDE_TRUE, GLIDE_FALSE, GLIDE_NO_SUCH_NOTE (appended to "no <type> variable has value
 *             reference <vr>"), GLIDE_STATE_MAGIC (the 8 bytes that begin a serialized FMU state) and
 *             GLIDE_STATE_KEEPS_START (1: an FMU state holds the failed initialization too);
 * and defines, after it, glide_log (send a message to the master's logger) and glide_other_mode (why a call is
 * refused in a running mode that does not allow it). C99; every function is static and works on one instance.
 */
#ifndef GLIDE_INSTANCE_H
#define GLIDE_INSTANCE_H

#include <stdlib.h>

#include "glide_values.h"

#if !defined(GLIDE_API) || !defined(GLIDE_STATE_MAGIC) || !defined(GLIDE_STATE_KEEPS_START) || \
    !defined(GLIDE_NO_SUCH_NOTE)
#error "define the API's names before including glide_instance.h (see its first comment)"
#endif

typedef enum { MODE_INSTANTIATED, MODE_INIT, MODE_STEP, MODE_EVENT, MODE_CONTINUOUS, MODE_TERMINATED } glide_mode;

typedef struct {
    glide_state s;
    glide_loaded_tables tab;  /* the species' tables and their token (the GUID / instantiation token) */
    int cosim;  /* instantiated for co-simulation (else model exchange) */
    glide_mode mode;
    glide_api api;
    int logging;
    int stop;  /* the master should end the simulation (landed) */
    int start_failed;  /* initialization was refused (logged); every step is refused until reset */
    char msg[1024];
    char start_msg[1100];
} glide_instance;

/* defined by the including file */
static void glide_log(glide_instance *c, glide_status status, const char *category, const char *message);
static const char *glide_other_mode(const glide_instance *c);

/* --- logging and refusals ------------------------------------------------------------------------------- */
/* the model's messages (glide_core.h) */
static void glide_logger(void *ctx, int level, const char *message)
{
    glide_log((glide_instance *)ctx, level ? GLIDE_ERROR : GLIDE_WARNING, level ? "logStatusError" : "logStatusWarning",
              message);
}

static glide_status glide_fail(glide_instance *c, glide_status status, const char *message)
{
    glide_log(c, status, status == GLIDE_ERROR ? "logStatusError" : "logStatusDiscard", message);
    return status;
}

/* initialization has ended and the FMU has not been terminated: the master may advance it */
static int glide_running(const glide_instance *c)
{
    return c->mode != MODE_INSTANTIATED && c->mode != MODE_INIT && c->mode != MODE_TERMINATED;
}

/* why the FMU's mode refuses a call; otherwise: in a running mode */
static const char *glide_mode_text(const glide_instance *c, const char *otherwise)
{
    return c->mode == MODE_INSTANTIATED ? "initialization has not begun (" GLIDE_API "EnterInitializationMode)"
         : c->mode == MODE_INIT ? "the FMU is in initialization mode (" GLIDE_API "ExitInitializationMode ends it)"
         : c->mode == MODE_TERMINATED ? "the FMU has been terminated (" GLIDE_API "Reset it first)"
         : otherwise;
}

/* refuse a call that the FMU's mode does not allow (GLIDE_ERROR, logged with the reason) */
static glide_status glide_wrong_mode(glide_instance *c, const char *call)
{
    snprintf(c->msg, sizeof c->msg, "%s refused: %s", call, glide_mode_text(c, glide_other_mode(c)));
    return glide_fail(c, GLIDE_ERROR, c->msg);
}

/* a get or set of a type that the FMU has no variables of (or of an unknown value reference): GLIDE_ERROR with
 * the first value reference logged, OK for none */
static glide_status glide_no_such(glide_instance *c, const char *type, const glide_vr vr[], size_t nvr)
{
    if (nvr == 0) return GLIDE_OK;
    snprintf(c->msg, sizeof c->msg, "no %s variable has value reference %u" GLIDE_NO_SUCH_NOTE, type,
             (unsigned)vr[0]);
    return glide_fail(c, GLIDE_ERROR, c->msg);
}

/* --- the instance and its modes ----------------------------------------------------------------------------- */
/* a new instance with the tables at the resource location (uri: FMI 2's URI, else FMI 3's path) whose token must be
 * `token`, and their defaults; NULL with the reason in text when the tables are refused (or without memory) */
static glide_instance *glide_new(int cosim, int logging, const char *location, int uri, const char *token, int fmi,
                                 char *text, size_t size)
{
    glide_instance *c = (glide_instance *)calloc(1, sizeof *c);
    if (!c) { snprintf(text, size, "out of memory for an instance"); return NULL; }
    if (glide_tables_load(location, uri, token, fmi, &c->tab, text, size)) {
        free(c);
        return NULL;
    }
    c->cosim = cosim;
    c->logging = logging ? 1 : 0;
    c->mode = MODE_INSTANTIATED;
    glide_defaults(&c->s, &c->tab.t);
    return c;
}

static void glide_delete(glide_instance *c)
{
    if (!c) return;
    glide_tables_free(&c->tab);
    free(c);
}

static glide_status glide_set_logging(glide_instance *c, int on)
{
    c->logging = on ? 1 : 0;
    return GLIDE_OK;
}

static glide_status glide_enter_initialization(glide_instance *c)
{
    if (c->mode != MODE_INSTANTIATED) {
        if (c->mode == MODE_INIT) return glide_wrong_mode(c, GLIDE_API "EnterInitializationMode");
        snprintf(c->msg, sizeof c->msg, GLIDE_API "EnterInitializationMode refused: initialization %s (" GLIDE_API
                 "Reset the FMU to initialize it again)", c->mode == MODE_TERMINATED
                 ? "ended and the FMU was terminated" : "has ended");
        return glide_fail(c, GLIDE_ERROR, c->msg);
    }
    c->mode = MODE_INIT;
    return GLIDE_OK;
}

static glide_status glide_exit_initialization(glide_instance *c)
{
    double t = c->s.time;
    if (c->mode != MODE_INIT) {
        if (c->mode == MODE_INSTANTIATED || c->mode == MODE_TERMINATED)
            return glide_wrong_mode(c, GLIDE_API "ExitInitializationMode");
        return glide_fail(c, GLIDE_ERROR, GLIDE_API "ExitInitializationMode refused: initialization has ended");
    }
    c->start_failed = glide_start(&c->s, glide_logger, c, c->msg, sizeof c->msg);
    if (c->start_failed) {  /* as the Python FMU: logged, and every step refused with the reason */
        snprintf(c->start_msg, sizeof c->start_msg, "glide FMU: cannot initialize: %s", c->msg);
        glide_fail(c, GLIDE_ERROR, c->start_msg);
    }
    c->s.time = t;
    c->mode = c->cosim ? MODE_STEP : MODE_EVENT;
    return GLIDE_OK;
}

static glide_status glide_terminate(glide_instance *c)
{
    c->mode = MODE_TERMINATED;
    return GLIDE_OK;
}

static glide_status glide_reset(glide_instance *c)
{
    glide_defaults(&c->s, &c->tab.t);
    c->mode = MODE_INSTANTIATED;
    c->stop = c->start_failed = 0;
    return GLIDE_OK;
}

/* enter mode when allowed (else the call is refused) */
static glide_status glide_enter_mode(glide_instance *c, int allowed, const char *call, glide_mode mode)
{
    if (!allowed) return glide_wrong_mode(c, call);
    c->mode = mode;
    return GLIDE_OK;
}

/* --- values ----------------------------------------------------------------------------------------------- */
/* A get of reals (Real / Float64) or, when reals is NULL, of booleans. Every value is written: an unknown value
 * reference gives NaN (false) there, the others their values, and the call GLIDE_ERROR with the first unknown one
 * logged. n_values: how many values the caller's array holds (FMI 3's nValues; FMI 2's arrays hold nvr). */
static glide_status glide_get_values(glide_instance *c, const char *type, const glide_vr vr[], size_t nvr,
                                     double reals[], glide_boolean booleans[], size_t n_values)
{
    size_t i, bad = nvr;
    if (n_values < nvr) {
        for (i = 0; i < n_values; i++)
            if (reals) reals[i] = NAN; else booleans[i] = GLIDE_FALSE;
        return glide_fail(c, GLIDE_ERROR, "fewer values than value references");
    }
    for (i = 0; i < nvr; i++) {
        int known, v = 0;
        if (reals) {
            known = glide_get_real(&c->s, vr[i], &reals[i]);
            if (!known) reals[i] = NAN;
        } else {
            known = glide_get_boolean(&c->s, vr[i], &v);
            booleans[i] = known && v ? GLIDE_TRUE : GLIDE_FALSE;
        }
        if (!known && bad == nvr) bad = i;
    }
    return bad == nvr ? GLIDE_OK : glide_no_such(c, type, &vr[bad], 1);
}

/* the value at vr cannot be set, and why */
static glide_status glide_set_refused(glide_instance *c, glide_vr vr, const char *why)
{
    snprintf(c->msg, sizeof c->msg, "value reference %u: %s", (unsigned)vr, why);
    return glide_fail(c, GLIDE_ERROR, c->msg);
}

/* a set of reals (Real / Float64) or, when reals is NULL, of booleans: refused once terminated, and at the first
 * value that cannot be set (the earlier ones are set) */
static glide_status glide_set_values(glide_instance *c, const char *call, const glide_vr vr[], size_t nvr,
                                     const double reals[], const glide_boolean booleans[], size_t n_values)
{
    int before_start = c->mode == MODE_INSTANTIATED || c->mode == MODE_INIT;
    size_t i;
    if (c->mode == MODE_TERMINATED) return glide_wrong_mode(c, call);
    if (n_values < nvr) return glide_fail(c, GLIDE_ERROR, "fewer values than value references");
    for (i = 0; i < nvr; i++) {
        const char *why = reals ? glide_set_real(&c->s, vr[i], reals[i], before_start)
                                : glide_set_boolean(&c->s, vr[i], booleans[i] ? 1 : 0, before_start);
        if (why) return glide_set_refused(c, vr[i], why);
    }
    return GLIDE_OK;
}

/* --- steps and events ------------------------------------------------------------------------------------- */
/* a co-simulation step from t by h: -1 refused outside step mode (otherwise: why, in a running mode), 1 refused
 * (the reason logged, the state where the step began), else glide_do_step's 0, 2 (landed) or 3 (had landed) */
static int glide_step(glide_instance *c, double t, double h, const char *otherwise)
{
    int r;
    if (c->mode != MODE_STEP) {
        char text[400];
        snprintf(text, sizeof text, "step at t = %g refused: " GLIDE_API "DoStep outside step mode: %s", t,
                 glide_mode_text(c, otherwise));
        glide_fail(c, GLIDE_ERROR, text);
        return -1;
    }
    r = c->start_failed ? 1 : glide_do_step(&c->s, t, h, glide_logger, c, c->msg, sizeof c->msg);
    if (r == 1) {
        char text[1200];
        snprintf(text, sizeof text, "step at t = %g refused: %s", t, c->start_failed ? c->start_msg : c->msg);
        glide_fail(c, GLIDE_ERROR, text);
    }
    return r;
}

/* the discrete update at an event (FMI 2 also after a completed integrator step): GLIDE_ERROR in a mode that
 * refuses it (logged; *stop 1, *failed 0), else GLIDE_OK with *stop (landed) and *failed (strict and out of the
 * data range: the reason in c->msg, for the caller to log) */
static glide_status glide_event_update(glide_instance *c, const char *call, int *stop, int *failed)
{
    *stop = 1;
    *failed = 0;
    if (!glide_running(c)) return glide_wrong_mode(c, call);
    *stop = glide_update_discrete(&c->s, glide_logger, c, c->msg, sizeof c->msg, failed);
    return GLIDE_OK;
}

static glide_status glide_set_time(glide_instance *c, const char *call, double time)
{
    if (c->mode == MODE_TERMINATED) return glide_wrong_mode(c, call);
    c->s.time = time;
    return GLIDE_OK;
}

#define GLIDE_STATES_TEXT "the glide model has 4 continuous states (x, z, vx, vz)"

static glide_status glide_set_continuous_states(glide_instance *c, const char *call, const double x[], size_t nx)
{
    if (c->mode == MODE_TERMINATED) return glide_wrong_mode(c, call);
    if (nx != GLIDE_N || !x) return glide_fail(c, GLIDE_ERROR, GLIDE_STATES_TEXT);
    glide_set_states(&c->s, x);
    return GLIDE_OK;
}

static glide_status glide_get_continuous_states(glide_instance *c, double x[], size_t nx)
{
    if (nx != GLIDE_N) return glide_fail(c, GLIDE_ERROR, GLIDE_STATES_TEXT);
    glide_get_states(&c->s, x);
    return GLIDE_OK;
}

/* the derivatives; NaN when the parameters or the input are invalid, the reason logged, and the call `invalid` */
static glide_status glide_get_derivatives(glide_instance *c, double derivatives[], size_t nx, glide_status invalid)
{
    if (nx != GLIDE_N) return glide_fail(c, GLIDE_ERROR, GLIDE_STATES_TEXT);
    if (glide_derivatives(&c->s, derivatives, c->msg, sizeof c->msg)) {
        derivatives[0] = derivatives[1] = derivatives[2] = derivatives[3] = NAN;
        glide_fail(c, GLIDE_ERROR, c->msg);
        return invalid;
    }
    return GLIDE_OK;
}

static glide_status glide_get_event_indicators(glide_instance *c, double indicators[], size_t ni)
{
    if (ni != 3) return glide_fail(c, GLIDE_ERROR, "the glide model has 3 event indicators");
    glide_event_indicators(&c->s, indicators);
    return GLIDE_OK;
}

static glide_status glide_get_nominals(double nominals[], size_t nx)
{
    size_t i;
    for (i = 0; i < nx; i++) nominals[i] = 1.0;
    return GLIDE_OK;
}

/* --- FMU states ------------------------------------------------------------------------------------------ */
/* the token first (glide_values.h): a state of another glide FMU is refused, in memory or serialized */
typedef struct {
    char token[GLIDE_TOKEN_SIZE];
    glide_state s;
    glide_mode mode;
    int stop;
#if GLIDE_STATE_KEEPS_START
    int start_failed;
#endif
} glide_snapshot;

static const char GLIDE_MAGIC[8] = GLIDE_STATE_MAGIC;

#define GLIDE_SERIALIZED_SIZE (GLIDE_STATE_HEADER + sizeof(glide_snapshot))

/* the FMU state given to overwrite (or none) is this FMU's */
static int glide_state_is_mine(const glide_instance *c, const void *state)
{
    return !state || glide_token_is_mine(((const glide_snapshot *)state)->token, c->tab.token);
}

/* the calls take their API's name (call) for the messages */
static glide_status glide_get_state(glide_instance *c, const char *call, void **state)
{
    glide_snapshot *snap;
    if (!state) {
        snprintf(c->msg, sizeof c->msg, "%s: no place for the FMU state given", call);
        return glide_fail(c, GLIDE_ERROR, c->msg);
    }
    if (!glide_state_is_mine(c, *state)) {
        snprintf(c->msg, sizeof c->msg, "%s: the FMU state given to overwrite was not made by this FMU", call);
        return glide_fail(c, GLIDE_ERROR, c->msg);
    }
    snap = *state ? (glide_snapshot *)*state : (glide_snapshot *)calloc(1, sizeof *snap);
    if (!snap) return glide_fail(c, GLIDE_ERROR, "out of memory for an FMU state");
    glide_token(snap->token, c->tab.token);
    snap->s = c->s; snap->mode = c->mode; snap->stop = c->stop;
    snap->s.tab = NULL;  /* no address in a state: set again from the instance when the state is restored */
#if GLIDE_STATE_KEEPS_START
    snap->start_failed = c->start_failed;
#endif
    *state = snap;
    return GLIDE_OK;
}

static glide_status glide_set_state(glide_instance *c, const char *call, const void *state)
{
    const glide_snapshot *snap = (const glide_snapshot *)state;
    if (!snap) return glide_fail(c, GLIDE_ERROR, "no FMU state given");
    if (!glide_token_is_mine(snap->token, c->tab.token)) {
        snprintf(c->msg, sizeof c->msg, "%s refused: the FMU state was made by another FMU (another species or "
                 "build); the state is unchanged", call);
        return glide_fail(c, GLIDE_ERROR, c->msg);
    }
    c->s = snap->s; c->mode = snap->mode; c->stop = snap->stop;
    c->s.tab = &c->tab.t;
#if GLIDE_STATE_KEEPS_START
    c->start_failed = snap->start_failed;
#endif
    return GLIDE_OK;
}

static glide_status glide_free_state(void **state)
{
    if (state && *state) { free(*state); *state = NULL; }
    return GLIDE_OK;
}

static glide_status glide_serialize_state(glide_instance *c, const char *call, const void *state, void *out,
                                          size_t size)
{
    if (!state || !glide_state_is_mine(c, state)) {
        snprintf(c->msg, sizeof c->msg, "%s: not an FMU state of this FMU", call);
        return glide_fail(c, GLIDE_ERROR, c->msg);
    }
    if (!out || size < GLIDE_SERIALIZED_SIZE) return glide_fail(c, GLIDE_ERROR, "buffer too small for the FMU state");
    glide_state_write((unsigned char *)out, GLIDE_MAGIC, c->tab.token, state, sizeof(glide_snapshot));
    return GLIDE_OK;
}

static glide_status glide_deserialize_state(glide_instance *c, const char *call, const void *in, size_t size,
                                            void **state)
{
    glide_snapshot *snap;
    char text[1200];
    if (!state) {
        snprintf(text, sizeof text, "%s: no place for the FMU state given", call);
        return glide_fail(c, GLIDE_ERROR, text);
    }
    if (glide_state_check((const unsigned char *)in, size, GLIDE_MAGIC, c->tab.token, sizeof(glide_snapshot), c->msg,
                          sizeof c->msg)) {
        snprintf(text, sizeof text, "%s refused: %s", call, c->msg);
        return glide_fail(c, GLIDE_ERROR, text);
    }
    if (!glide_state_is_mine(c, *state)) {
        snprintf(text, sizeof text, "%s: the FMU state given to overwrite was not made by this FMU", call);
        return glide_fail(c, GLIDE_ERROR, text);
    }
    snap = *state ? (glide_snapshot *)*state : (glide_snapshot *)malloc(sizeof *snap);
    if (!snap) return glide_fail(c, GLIDE_ERROR, "out of memory for an FMU state");
    memcpy(snap, (const unsigned char *)in + GLIDE_STATE_HEADER, sizeof *snap);
    snap->s.tab = NULL;  /* whatever address the bytes held: glide_set_state points the state at the instance's tables */
    *state = snap;
    return GLIDE_OK;
}

/* --- beyond FMI: the FMU's own coefficient tables, for checks against the fitted splines ------------------ */
/* The derivative of order nu (0-3) of CL (which = 0) or CD (which = 1) at angle of attack alpha (rad) in the tables
 * of the instance (an fmi2Component / fmi3Instance), end pieces continued past the data range (as scipy's
 * splines); NaN without an instance. */
double glide_coefficient(void *instance, int which, int nu, double alpha)
{
    if (!instance) return NAN;
    return glide_coefficient_derivative_t(&((glide_instance *)instance)->tab.t, which, nu, alpha);
}

#endif
