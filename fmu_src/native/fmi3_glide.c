/* The FMI 3.0 C API (co-simulation and model exchange) of glide's native FMU, written for glide.
 *
 * The model is glide_core.h (mirroring glidecore/runtime/core.py); glide_model.h (generated once per FMI version)
 * holds the value references: time 0, then the order of glidecore.fmu.spec.VARIABLES from 1, the three event
 * indicators and der(x) ... der(vz), as in the Python-based FMI 3 FMU; the species' tables and defaults are read at
 * instantiation from resources/glide_tables.bin (glide_tables.h: checked against the instantiation token, which is
 * their hash, and against every bound before use), so that this one binary serves every species. The instance, its
 * modes,
 * the variables and the FMU states are glide_instance.h, shared with fmi2_glide.c; this file holds the FMI 3
 * signatures and their glue. Every instance owns its state; nothing global is mutable. C99, libc and libm only;
 * built with -std=c99 -Wall -Wextra -Werror.
 * Behaviour as the Python FMU (fmu_src/slave_fmi3.py): a co-simulation step that cannot be taken returns
 * fmi3Error with the reason logged and the state unchanged; after touchdown the next step returns OK with
 * terminateSimulation set; at touchdown fmi3UpdateDiscreteStates asks the master to stop.
 * Every output argument is written, on errors too (NaN, false, 0, "" where there is no value; an unknown value
 * reference in a get gives NaN / false there and the call fmi3Error), so that no host reads what it pre-set
 * (tests/test_strict_master.py).
 */
#include "fmi3Functions.h"

typedef fmi3Status glide_status;
typedef fmi3ValueReference glide_vr;
typedef fmi3Boolean glide_boolean;
typedef struct { fmi3InstanceEnvironment env; fmi3LogMessageCallback log; } glide_api;

#define GLIDE_API "fmi3"
#define GLIDE_OK fmi3OK
#define GLIDE_WARNING fmi3Warning
#define GLIDE_ERROR fmi3Error
#define GLIDE_TRUE fmi3True
#define GLIDE_FALSE fmi3False
#define GLIDE_NO_SUCH_NOTE " (the glide FMU has Float64 and Boolean variables)"
#define GLIDE_STATE_MAGIC {'g', 'l', 'i', 'd', 'e', 'S', '0', '4'}
#define GLIDE_STATE_KEEPS_START 1  /* an FMI 3 FMU state holds the failed initialization too */

#include "glide_instance.h"

static void glide_log(glide_instance *c, fmi3Status status, const char *category, const char *message)
{
    if (c->api.log) c->api.log(c->api.env, status, category, message);
}

static const char *glide_other_mode(const glide_instance *c)
{
    return c->cosim ? "the FMU is not in step mode (fmi3EnterStepMode)" : "the FMU was instantiated for model exchange";
}

static fmi3Status glide_unsupported(fmi3Instance instance, const char *what)
{
    glide_instance *c = (glide_instance *)instance;
    snprintf(c->msg, sizeof c->msg, "%s is not provided by the glide FMU", what);
    return glide_fail(c, fmi3Error, c->msg);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    (void)nCategories; (void)categories;
    return glide_set_logging((glide_instance *)instance, loggingOn);
}

static fmi3Instance glide_instantiate(fmi3String instanceName, fmi3String token, fmi3String resourcePath, int cosim,
                                      fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log)
{
    glide_instance *c;
    char text[1200];
    (void)instanceName;
    c = glide_new(cosim, loggingOn, resourcePath, 0, token, 3, text, sizeof text);
    if (!c) {  /* the tables are missing, altered, not this token's, or out of bounds: refused, with the reason */
        char full[1300];
        snprintf(full, sizeof full, "fmi3Instantiate refused: %s", text);
        if (log) log(env, fmi3Error, "logStatusError", full);
        return NULL;
    }
    c->api.env = env;
    c->api.log = log;
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)visible;
    return glide_instantiate(instanceName, instantiationToken, resourcePath, 0, loggingOn, instanceEnvironment,
                             logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)visible; (void)eventModeUsed; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    return glide_instantiate(instanceName, instantiationToken, resourcePath, 1, loggingOn, instanceEnvironment,
                             logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "the glide FMU supports co-simulation and model exchange, not scheduled execution");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { glide_delete((glide_instance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    glide_instance *c = (glide_instance *)instance;
    fmi3Status status = glide_enter_initialization(c);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (status == fmi3OK) c->s.time = startTime;
    return status;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { return glide_exit_initialization(instance); }

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return glide_enter_mode(instance, glide_running(instance), "fmi3EnterEventMode", MODE_EVENT);
}

fmi3Status fmi3Terminate(fmi3Instance instance) { return glide_terminate(instance); }
fmi3Status fmi3Reset(fmi3Instance instance) { return glide_reset(instance); }

/* --- Float64 and Boolean ----------------------------------------------------------------------------------- */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    return glide_get_values(instance, "Float64", vr, nvr, values, NULL, nValues);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues)
{
    return glide_set_values(instance, "fmi3SetFloat64", vr, nvr, values, NULL, nValues);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    return glide_get_values(instance, "Boolean", vr, nvr, NULL, values, nValues);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues)
{
    return glide_set_values(instance, "fmi3SetBoolean", vr, nvr, NULL, values, nValues);
}

/* --- the types without variables: every value written (0, "", NULL, inactive), and fmi3Error for any value
 * reference. fmi3GetFloat32 ... fmi3SetUInt64 (Float32, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64): */
#define GLIDE_NO_NUMBERS(T)                                                                                      \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3##T values[],    \
                          size_t nValues)                                                                        \
    {                                                                                                            \
        size_t i;                                                                                                \
        for (i = 0; i < nValues; i++) values[i] = 0;                                                             \
        return glide_no_such(instance, #T, vr, nvr);                                                             \
    }                                                                                                            \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,                      \
                          const fmi3##T values[], size_t nValues)                                                \
    {                                                                                                            \
        (void)values; (void)nValues;                                                                             \
        return glide_no_such(instance, #T, vr, nvr);                                                             \
    }

GLIDE_NO_NUMBERS(Float32)
GLIDE_NO_NUMBERS(Int8)
GLIDE_NO_NUMBERS(UInt8)
GLIDE_NO_NUMBERS(Int16)
GLIDE_NO_NUMBERS(UInt16)
GLIDE_NO_NUMBERS(Int32)
GLIDE_NO_NUMBERS(UInt32)
GLIDE_NO_NUMBERS(Int64)
GLIDE_NO_NUMBERS(UInt64)

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                      size_t nValues)
{
    size_t i;
    for (i = 0; i < nValues; i++) values[i] = "";
    return glide_no_such(instance, "String", vr, nvr);
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                      size_t nValues)
{
    (void)values; (void)nValues;
    return glide_no_such(instance, "String", vr, nvr);
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    size_t i;
    for (i = 0; i < nValues; i++) { valueSizes[i] = 0; values[i] = NULL; }
    return glide_no_such(instance, "Binary", vr, nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return glide_no_such(instance, "Binary", vr, nvr);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    size_t i;
    for (i = 0; i < nvr; i++) values[i] = fmi3ClockInactive;
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)values;
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    if (nDependencies) *nDependencies = 0;
    return glide_unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return glide_unsupported(instance, "fmi3GetVariableDependencies");
}

/* --- FMU state ---------------------------------------------------------------------------------------- */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    return glide_get_state(instance, "fmi3GetFMUState", state);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state)
{
    return glide_set_state(instance, "fmi3SetFMUState", state);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state)
{
    (void)instance;
    return glide_free_state(state);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size)
{
    (void)state;
    if (!size)
        return glide_fail((glide_instance *)instance, fmi3Error, "fmi3SerializedFMUStateSize: no place for the size");
    *size = GLIDE_SERIALIZED_SIZE;
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte serializedState[], size_t size)
{
    return glide_serialize_state(instance, "fmi3SerializeFMUState", state, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *state)
{
    return glide_deserialize_state(instance, "fmi3DeserializeFMUState", serializedState, size, state);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    size_t i;
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    for (i = 0; i < nSensitivity; i++) sensitivity[i] = NAN;
    return glide_unsupported(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    size_t i;
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    for (i = 0; i < nSensitivity; i++) sensitivity[i] = NAN;
    return glide_unsupported(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { return glide_unsupported(instance, "configuration mode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { return glide_unsupported(instance, "configuration mode"); }

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    size_t i;
    for (i = 0; i < nvr; i++) { intervals[i] = 0.0; qualifiers[i] = fmi3IntervalNotYetKnown; }
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    size_t i;
    for (i = 0; i < nvr; i++) { counters[i] = 0; resolutions[i] = 1; qualifiers[i] = fmi3IntervalNotYetKnown; }
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
{
    size_t i;
    for (i = 0; i < nvr; i++) shifts[i] = 0.0;
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{
    size_t i;
    for (i = 0; i < nvr; i++) { counters[i] = 0; resolutions[i] = 1; }
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    (void)intervals;
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)counters; (void)resolutions;
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)shifts;
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)counters; (void)resolutions;
    return glide_no_such(instance, "Clock", vr, nvr);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { (void)instance; return fmi3OK; }

/* strict and out of the data range: logged, terminateSimulation set, and fmi3OK */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    int failed, stop;
    fmi3Status status;
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3True;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    status = glide_event_update(instance, "fmi3UpdateDiscreteStates", &stop, &failed);
    if (status != fmi3OK) return status;
    *terminateSimulation = (stop || failed) ? fmi3True : fmi3False;
    if (failed) glide_fail(instance, fmi3Error, ((glide_instance *)instance)->msg);
    return fmi3OK;
}

/* --- model exchange --------------------------------------------------------------------------------------- */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return glide_enter_mode(instance, glide_running(instance), "fmi3EnterContinuousTimeMode", MODE_CONTINUOUS);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)instance; (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    return glide_set_time(instance, "fmi3SetTime", time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx)
{
    return glide_set_continuous_states(instance, "fmi3SetContinuousStates", x, nx);
}

/* as the Python FMU: NaN where the derivatives are undefined, the reason logged, and fmi3OK */
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nx)
{
    return glide_get_derivatives(instance, derivatives, nx, fmi3OK);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t ni)
{
    return glide_get_event_indicators(instance, eventIndicators, ni);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx)
{
    return glide_get_continuous_states(instance, x, nx);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx)
{
    (void)instance;
    return glide_get_nominals(nominals, nx);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) { (void)instance; *n = 3; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) { (void)instance; *n = GLIDE_N; return fmi3OK; }

/* --- co-simulation -------------------------------------------------------------------------------------- */
fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    glide_instance *c = (glide_instance *)instance;
    return glide_enter_mode(c, glide_running(c) && c->cosim, "fmi3EnterStepMode", MODE_STEP);
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    size_t i;
    (void)vr; (void)nvr; (void)orders;
    for (i = 0; i < nValues; i++) values[i] = NAN;
    return glide_unsupported(instance, "fmi3GetOutputDerivatives");
}

/* a step that cannot be taken is fmi3Error (the reason logged, the state unchanged); after touchdown the next step
 * sets terminateSimulation */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    glide_instance *c = (glide_instance *)instance;
    int r;
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = currentCommunicationPoint;
    r = glide_step(c, currentCommunicationPoint, communicationStepSize, glide_other_mode(c));
    if (r < 0 || r == 1) return fmi3Error;
    *lastSuccessfulTime = currentCommunicationPoint + communicationStepSize;
    if (r == 3) { c->stop = 1; *terminateSimulation = fmi3True; }
    return fmi3OK;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return glide_unsupported(instance, "scheduled execution");
}
