/* The FMI 2.0 C API (co-simulation and model exchange) of glide's native FMU, written for glide.
 *
 * The model is glide_core.h (mirroring glidecore/runtime/core.py); glide_model.h (generated once per FMI version)
 * holds the value references (the order of glidecore.fmu.spec.VARIABLES); the species' tables and defaults are read
 * at instantiation from resources/glide_tables.bin (glide_tables.h: checked against the GUID, which is their
 * hash, and against every bound before use), so that this one binary serves every species. The instance, its modes,
 * the variables and the FMU states are glide_instance.h, shared with fmi3_glide.c; this file holds the FMI 2
 * signatures and their glue. Every instance owns its state; nothing global is mutable. C99, libc and libm only;
 * built with -std=c99 -Wall -Wextra -Werror.
 * Every output argument is written, on errors too (NaN, false, 0, "" where there is no value; an unknown value
 * reference in a get gives NaN / false there and the call fmi2Error), so that no host reads what it pre-set
 * (tests/test_strict_master.py).
 */
#include "fmi2Functions.h"

typedef fmi2Status glide_status;
typedef fmi2ValueReference glide_vr;
typedef fmi2Boolean glide_boolean;
typedef struct { fmi2CallbackFunctions cb; char *name; } glide_api;

#define GLIDE_API "fmi2"
#define GLIDE_OK fmi2OK
#define GLIDE_WARNING fmi2Warning
#define GLIDE_ERROR fmi2Error
#define GLIDE_TRUE fmi2True
#define GLIDE_FALSE fmi2False
#define GLIDE_NO_SUCH_NOTE ""
#define GLIDE_STATE_MAGIC {'g', 'l', 'i', 'd', 'e', 'S', '0', '2'}
#define GLIDE_STATE_KEEPS_START 0  /* an FMI 2 FMU state holds the glide state, the mode and the stop */

#include "glide_instance.h"

/* the message goes as the logger's format string, with every % doubled: masters that cannot read C varargs
 * (fmpy's ctypes callback) see the text itself, and printf-style masters print it unchanged */
static void glide_send(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status, const char *category,
                       const char *message)
{
    char text[2400];
    size_t i, j = 0;
    if (!cb->logger) return;
    for (i = 0; message[i] && j + 2 < sizeof text; i++) {
        if (message[i] == '%') text[j++] = '%';
        text[j++] = message[i];
    }
    text[j] = '\0';
    cb->logger(cb->componentEnvironment, name, status, category, text);
}

static void glide_log(glide_instance *c, fmi2Status status, const char *category, const char *message)
{
    glide_send(&c->api.cb, c->api.name, status, category, message);
}

static const char *glide_other_mode(const glide_instance *c)
{
    (void)c;
    return "not allowed in this mode";
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    (void)nCategories; (void)categories;
    return glide_set_logging((glide_instance *)comp, loggingOn);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    glide_instance *c;
    char text[1200];
    (void)visible;
    if (!functions) return NULL;
    c = glide_new(fmuType == fmi2CoSimulation, loggingOn, fmuResourceLocation, 1, fmuGUID, 2, text, sizeof text);
    if (!c) {  /* the tables are missing, altered, not this GUID's, or out of bounds: refused, with the reason */
        char full[1300];
        snprintf(full, sizeof full, "fmi2Instantiate refused: %s", text);
        glide_send(functions, instanceName ? instanceName : "glide", fmi2Error, "logStatusError", full);
        return NULL;
    }
    c->api.cb = *functions;
    c->api.name = (char *)malloc(strlen(instanceName ? instanceName : "glide") + 1);
    if (!c->api.name) { glide_delete(c); return NULL; }
    strcpy(c->api.name, instanceName ? instanceName : "glide");
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    glide_instance *c = (glide_instance *)comp;
    if (!c) return;
    free(c->api.name);
    glide_delete(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((glide_instance *)comp)->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) { return glide_enter_initialization(comp); }
fmi2Status fmi2ExitInitializationMode(fmi2Component comp) { return glide_exit_initialization(comp); }
fmi2Status fmi2Terminate(fmi2Component comp) { return glide_terminate(comp); }
fmi2Status fmi2Reset(fmi2Component comp) { return glide_reset(comp); }

/* --- values --------------------------------------------------------------------------------------------- */
fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    return glide_get_values(comp, "Real", vr, nvr, value, NULL, nvr);
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    return glide_set_values(comp, "fmi2SetReal", vr, nvr, value, NULL, nvr);
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    size_t i;
    for (i = 0; i < nvr; i++) value[i] = 0;
    return glide_no_such(comp, "Integer", vr, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)value;
    return glide_no_such(comp, "Integer", vr, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    return glide_get_values(comp, "Boolean", vr, nvr, NULL, value, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    return glide_set_values(comp, "fmi2SetBoolean", vr, nvr, NULL, value, nvr);
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    size_t i;
    for (i = 0; i < nvr; i++) value[i] = "";
    return glide_no_such(comp, "String", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)value;
    return glide_no_such(comp, "String", vr, nvr);
}

/* --- FMU state ---------------------------------------------------------------------------------------- */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    return glide_get_state(comp, "fmi2GetFMUstate", state);
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    return glide_set_state(comp, "fmi2SetFMUstate", state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    (void)comp;
    return glide_free_state(state);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    (void)comp; (void)state;
    *size = GLIDE_SERIALIZED_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte serializedState[], size_t size)
{
    return glide_serialize_state(comp, "fmi2SerializeFMUstate", state, serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *state)
{
    return glide_deserialize_state(comp, "fmi2DeSerializeFMUstate", serializedState, size, state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    size_t i;
    (void)vUnknown_ref; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    for (i = 0; i < nUnknown; i++) dvUnknown[i] = NAN;
    return glide_fail(comp, fmi2Error, "directional derivatives are not provided");
}

/* --- co-simulation -------------------------------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return glide_fail(comp, fmi2Error, "input derivatives are not supported (canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    size_t i;
    (void)vr; (void)order;
    for (i = 0; i < nvr; i++) value[i] = NAN;
    return glide_fail(comp, fmi2Error, "output derivatives are not provided");
}

/* a refused step (strict and out of the data range, invalid parameters or input, a step size that is not finite,
 * positive and at most GLIDE_MAX_STEP) is fmi2Discard with fmi2Terminated true: FMI 2 section 4.2.3, the slave
 * wants to end the simulation (with false a strict master retries the same step for ever); the state stays where
 * the step began. fmi2Error outside step mode. Landing stops the master, and a step after it is fmi2Discard. */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    glide_instance *c = (glide_instance *)comp;
    int r;
    (void)noSetFMUStatePriorToCurrentPoint;
    r = glide_step(c, currentCommunicationPoint, communicationStepSize, "the FMU was instantiated for model exchange");
    if (r < 0) return fmi2Error;
    if (r == 1 || r == 2 || r == 3) c->stop = 1;
    return r == 1 || r == 3 ? fmi2Discard : fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    return glide_fail(comp, fmi2Error, "steps run synchronously: nothing to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    (void)comp; (void)s;
    if (!value) return fmi2Error;
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    glide_instance *c = (glide_instance *)comp;
    if (!value) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *value = c->s.time; return fmi2OK; }
    *value = NAN;  /* no other Real status exists */
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)comp; (void)s;
    if (value) *value = 0;  /* no Integer status exists */
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    glide_instance *c = (glide_instance *)comp;
    if (!value) return fmi2Error;
    if (s == fmi2Terminated) { *value = c->stop ? fmi2True : fmi2False; return fmi2OK; }
    *value = fmi2False;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)comp; (void)s;
    if (value) *value = "";  /* steps run synchronously: no pending status */
    return fmi2Discard;
}

/* --- model exchange --------------------------------------------------------------------------------------- */
fmi2Status fmi2EnterEventMode(fmi2Component comp)
{
    return glide_enter_mode(comp, glide_running(comp), "fmi2EnterEventMode", MODE_EVENT);
}

/* strict and out of the data range: fmi2Error, logged */
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info)
{
    int failed, stop;
    fmi2Status status = glide_event_update(comp, "fmi2NewDiscreteStates", &stop, &failed);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = stop ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    if (status != fmi2OK) return status;
    return failed ? glide_fail(comp, fmi2Error, ((glide_instance *)comp)->msg) : fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp)
{
    return glide_enter_mode(comp, glide_running(comp), "fmi2EnterContinuousTimeMode", MODE_CONTINUOUS);
}

/* nothing happens at a completed step: touchdown and the data-range edges are state events (the event indicators),
 * handled in fmi2NewDiscreteStates, which asks to terminate after touchdown, so that the host has recorded the
 * touchdown state (as FMI 3); asking here ended the run before the host recorded the touchdown row (issue 32) */
fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    glide_instance *c = (glide_instance *)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    if (!glide_running(c)) {
        *terminateSimulation = fmi2True;
        return glide_wrong_mode(c, "fmi2CompletedIntegratorStep");
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) { return glide_set_time(comp, "fmi2SetTime", time); }

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx)
{
    return glide_set_continuous_states(comp, "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx)
{
    return glide_get_derivatives(comp, derivatives, nx, fmi2Error);
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real eventIndicators[], size_t ni)
{
    return glide_get_event_indicators(comp, eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx)
{
    return glide_get_continuous_states(comp, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[], size_t nx)
{
    (void)comp;
    return glide_get_nominals(x_nominal, nx);
}
