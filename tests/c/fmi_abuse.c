/* Drives one co-simulation FMU binary through every FMI 2.0 call with bad arguments, calls
 * out of order and random finite and non-finite values, and checks the FMU's side of the
 * contract. Meant to run under valgrind or AddressSanitizer, which catch the memory errors.
 *
 *   fmi_abuse BINARY.so GUID SEED OPS RCAUS ICAUS BCAUS
 *
 * RCAUS, ICAUS and BCAUS give the causality of the Real, Integer (and Enumeration) and
 * Boolean variables, one letter per value reference 0, 1, ...: p parameter, c calculated
 * parameter, i input, o output; "-" when the FMU has none of that type. OPS is the number of
 * random operations after the fixed sequence. The environment variable FMI_ABUSE_RESOURCES
 * is passed as fmuResourceLocation (an FMU that needs its resources: the plant).
 *
 * Checked for every call: the status is a valid fmi2Status; a call that the FMI standard
 * (or the glue's documented checks) does not allow returns fmi2Error or worse; an fmi2Error
 * returned by a live instance with a logger comes with at least one log message; a getter
 * writes initialized values into exactly-sized heap buffers. Prints one summary line and
 * exits 1 on any violation, 2 on a usage or loading problem.
 */
#define _POSIX_C_SOURCE 200809L
#include "dl.h"
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "harness.h"

/* ------------------------------------------------------------------------ the API --- */

#define API_FUNCTIONS(X)                                                                    \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance)    \
    X(SetupExperiment) X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate)   \
    X(Reset) X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) X(SetReal) X(SetInteger)  \
    X(SetBoolean) X(SetString) X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate)               \
    X(SerializedFMUstateSize) X(SerializeFMUstate) X(DeSerializeFMUstate)                  \
    X(GetDirectionalDerivative) X(SetRealInputDerivatives) X(GetRealOutputDerivatives)     \
    X(DoStep) X(CancelStep) X(GetStatus) X(GetRealStatus) X(GetIntegerStatus)              \
    X(GetBooleanStatus) X(GetStringStatus)

#define API_FIELD(name) fmi2##name##TYPE *name;
static struct { API_FUNCTIONS(API_FIELD) } api;

static const char *guid;
static const char *resources; /* fmuResourceLocation: $FMI_ABUSE_RESOURCES or a dummy URI */
static size_t n_r, n_i, n_b;
static const char *caus_r, *caus_i, *caus_b;

/* ----------------------------------------------------------------- bookkeeping --- */

static unsigned long status_count[6];
static unsigned long steps_ok, inits_ok, states_restored, log_messages;

/* What the harness knows of an instance's FMI state. */
typedef enum { H_INSTANTIATED, H_INIT, H_STEP, H_TERMINATED, H_ERROR } HState;
static const char *hstate_name[] = {"instantiated", "initialization", "stepComplete",
                                    "terminated", "error"};

typedef struct {
    unsigned long messages;
    unsigned long errors; /* messages with status >= fmi2Error */
    char name[32];
} LogEnv;

typedef struct {
    fmi2Component c;
    fmi2CallbackFunctions cb; /* must stay valid while the instance lives */
    LogEnv env;
    int has_logger;
    HState state;
    double time;
    /* start values read at instantiation, for "sane" random values */
    fmi2Real *start_r;
    fmi2Integer *start_i;
} Inst;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[2048];
    va_list ap;
    LogEnv *e = (LogEnv *)env;
    log_messages++;
    if (e == NULL) {
        VIOLATION("logger called with a NULL componentEnvironment");
        return;
    }
    e->messages++;
    if ((int)status >= (int)fmi2Error) e->errors++;
    EXPECT((int)status >= 0 && (int)status <= 5, "log message with status %d", (int)status);
    EXPECT(category != NULL, "log message without category");
    EXPECT(name != NULL && strcmp(name, e->name) == 0, "log message with instance name '%s'",
           name != NULL ? name : "(null)");
    if (message == NULL) {
        VIOLATION("log message is NULL");
        return;
    }
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap); /* touches every argument: valgrind checks */
    va_end(ap);
    if (getenv("FMI_ABUSE_VERBOSE") != NULL)
        fprintf(stderr, "  [%s %d %s] %s\n", name, (int)status, category, text);
}

/* The instance's message count just before the call POST makes: the call's argument is a
 * comma expression that takes it first (the order in which a function's arguments are
 * evaluated is unspecified: clang evaluates the call before a count passed beside it). */
static unsigned long logs_before;

/* Common check for a status returned by a call on instance `in` (NULL: an invalid handle). */
static fmi2Status post(Inst *in, fmi2Status st, const char *what, int must_fail, int line) {
    const int logged = in == NULL || !in->has_logger || in->env.messages != logs_before;
    if (!check_status(line, what, (int)st, 5, must_fail, in != NULL ? hstate_name[in->state] : "-",
                      logged))
        return fmi2Fatal;
    status_count[st]++;
    if (st == fmi2Pending) violation(line, "%s returned fmi2Pending (no asynchronous steps)", what);
    return st;
}
#define POST(in, call, what, must_fail) \
    post((in), (logs_before = (in) != NULL ? (in)->env.messages : 0, (call)), (what), \
         (must_fail), __LINE__)

/* --------------------------------------------------------------------- random --- */


/* A value of any kind: NaN, infinities, extremes, subnormals, signed zeros, or near the start
 * value (most often, so that the FMU also gets far enough to step). */
static double random_real(const Inst *in, fmi2ValueReference vr) {
    const double start = in != NULL && vr < n_r ? in->start_r[vr] : 0.0;
    switch (rnd(24)) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return DBL_MAX;
    case 4: return -DBL_MAX;
    case 5: return rnd(2) ? 1e300 : -1e300;
    case 6: return 4.9406564584124654e-324;
    case 7: return DBL_MIN;
    case 8: return 0.0;
    case 9: return -0.0;
    case 10: return -start;
    case 11: return uniform(-1e3, 1e3);
    case 12: return start * 1e6;
    case 13: case 14: case 15:
        return start == 0.0 ? uniform(-0.1, 0.1) : start * uniform(0.5, 1.5);
    default: return start;
    }
}

static fmi2Integer random_integer(const Inst *in, fmi2ValueReference vr) {
    const fmi2Integer start = in != NULL && vr < n_i ? in->start_i[vr] : 0;
    switch (rnd(14)) {
    case 0: return INT_MIN;
    case 1: return INT_MAX;
    case 2: return -1;
    case 3: return 0;
    case 4: return 1;
    case 5: return 2;
    case 6: return 3;
    case 7: return 101;
    case 8: return start > INT_MIN ? start - 1 : start;
    case 9: return start < INT_MAX ? start + 1 : start;
    default: return start;
    }
}

static fmi2Boolean random_boolean(void) {
    static const fmi2Boolean values[] = {fmi2False, fmi2True, 2, -1, fmi2True, fmi2False};
    return values[rnd(sizeof values / sizeof values[0])];
}

/* ------------------------------------------------------------------- helpers --- */


static char causality(char type, fmi2ValueReference vr) {
    const char *c = type == 'r' ? caus_r : type == 'i' ? caus_i : caus_b;
    size_t n = type == 'r' ? n_r : type == 'i' ? n_i : n_b;
    return vr < n ? c[vr] : '?';
}

/* Can a variable of this causality be set in harness state s (the glue's rules)? */
static int settable(char caus, HState s) {
    if (s != H_INSTANTIATED && s != H_INIT && s != H_STEP) return 0;
    if (caus == 'o' || caus == 'c' || caus == '?') return 0;
    if (caus == 'p' && s == H_STEP) return 0;
    return 1;
}

/* Are the getters allowed in harness state s? FMI 2.0 allows fmi2GetXXX from initialization
 * mode on, not in the instantiated state. */
static int gettable(HState s) { return s != H_INSTANTIATED; }

static size_t count_of(char type) { return type == 'r' ? n_r : type == 'i' ? n_i : n_b; }

static void read_starts(Inst *in) {
    size_t k;
    fmi2ValueReference *vr = xmalloc((n_r + n_i) * sizeof *vr);
    for (k = 0; k < n_r + n_i; k++) vr[k] = (fmi2ValueReference)(k < n_r ? k : k - n_r);
    in->start_r = xmalloc(n_r * sizeof *in->start_r);
    in->start_i = xmalloc(n_i * sizeof *in->start_i);
    if (n_r > 0)
        POST(in, api.GetReal(in->c, vr, n_r, in->start_r), "GetReal(all, instantiated)", 1);
    /* the start values, read in initialization mode, then back to instantiated */
    POST(in, api.EnterInitializationMode(in->c), "EnterInitializationMode(read starts)", 0);
    POST(in, api.GetReal(in->c, vr, n_r, in->start_r), "GetReal(all, initialization)", 0);
    POST(in, api.GetInteger(in->c, vr + n_r, n_i, in->start_i), "GetInteger(all)", 0);
    POST(in, api.Reset(in->c), "Reset(read starts)", 0);
    for (k = 0; k < n_r; k++)
        if (!isfinite(in->start_r[k])) in->start_r[k] = 0.0; /* also an uninitialized read */
    free(vr);
}

static int instantiate(Inst *in, const char *name, int with_logger) {
    memset(in, 0, sizeof *in);
    snprintf(in->env.name, sizeof in->env.name, "%s", name);
    in->cb.logger = with_logger ? logger : NULL;
    in->cb.allocateMemory = calloc;
    in->cb.freeMemory = free;
    in->cb.stepFinished = NULL;
    in->cb.componentEnvironment = &in->env;
    in->has_logger = with_logger;
    in->c = api.Instantiate(in->env.name, fmi2CoSimulation, guid, resources, &in->cb,
                            fmi2False, rnd(2) ? fmi2True : fmi2False);
    calls++;
    if (in->c == NULL) {
        VIOLATION("fmi2Instantiate with valid arguments returned NULL");
        return 0;
    }
    in->state = H_INSTANTIATED;
    in->time = 0.0;
    read_starts(in);
    return 1;
}

static void free_instance(Inst *in) {
    if (in->c != NULL) api.FreeInstance(in->c);
    calls++;
    free(in->start_r);
    free(in->start_i);
    in->c = NULL;
    in->start_r = NULL;
    in->start_i = NULL;
}

/* Read every variable of every type into exactly-sized heap buffers and branch on each value,
 * so that an uninitialized or out-of-bounds write shows up under valgrind. */
static fmi2Status read_all(Inst *in, int check_outputs_finite) {
    size_t k, n = n_r > n_i ? (n_r > n_b ? n_r : n_b) : (n_i > n_b ? n_i : n_b);
    fmi2ValueReference *vr = xmalloc(n * sizeof *vr);
    fmi2Real *r = xmalloc(n_r * sizeof *r);
    fmi2Integer *iv = xmalloc(n_i * sizeof *iv);
    fmi2Boolean *b = xmalloc(n_b * sizeof *b);
    fmi2Status st, worst = fmi2OK;
    for (k = 0; k < n; k++) vr[k] = (fmi2ValueReference)k;
    st = POST(in, api.GetReal(in->c, vr, n_r, r), "GetReal(all)", 0);
    if (st > worst) worst = st;
    if (st <= fmi2Warning) {
        for (k = 0; k < n_r; k++) {
            int finite = isfinite(r[k]) != 0;
            if (check_outputs_finite && caus_r[k] == 'o')
                EXPECT(finite, "output Real %zu is %g after a successful doStep", k, r[k]);
        }
    }
    if (st >= fmi2Error && gettable(in->state) && in->state != H_ERROR) in->state = H_ERROR;
    st = POST(in, api.GetInteger(in->c, vr, n_i, iv), "GetInteger(all)", 0);
    if (st > worst) worst = st;
    if (st <= fmi2Warning) {
        long sum = 0;
        for (k = 0; k < n_i; k++) sum += iv[k] > 0 ? 1 : 0;
        if (sum < 0) fputc('?', stderr);
    }
    st = POST(in, api.GetBoolean(in->c, vr, n_b, b), "GetBoolean(all)", 0);
    if (st > worst) worst = st;
    if (st <= fmi2Warning) {
        for (k = 0; k < n_b; k++)
            EXPECT(b[k] == fmi2True || b[k] == fmi2False, "Boolean %zu read as %d", k, (int)b[k]);
    }
    free(vr);
    free(r);
    free(iv);
    free(b);
    return worst;
}

/* ------------------------------------------------------------ lifecycle calls --- */

static fmi2Status do_setup(Inst *in, double start, int stop_defined, double stop) {
    int must = in->state != H_INSTANTIATED || !isfinite(start) ||
               (stop_defined && !(stop >= start));
    HState before = in->state;
    fmi2Status st = POST(in, api.SetupExperiment(in->c, fmi2False, 0.0, start,
                                                 stop_defined ? fmi2True : fmi2False, stop),
                         "SetupExperiment", must);
    if (st <= fmi2Warning) in->time = start;
    else if (before == H_INSTANTIATED) in->state = H_ERROR;
    return st;
}

static fmi2Status do_enter(Inst *in) {
    fmi2Status st = POST(in, api.EnterInitializationMode(in->c), "EnterInitializationMode",
                         in->state != H_INSTANTIATED);
    if (st <= fmi2Warning) in->state = H_INIT;
    return st;
}

static fmi2Status do_exit(Inst *in) {
    HState before = in->state;
    fmi2Status st = POST(in, api.ExitInitializationMode(in->c), "ExitInitializationMode",
                         in->state != H_INIT);
    if (st <= fmi2Warning) {
        in->state = H_STEP;
        inits_ok++;
    } else if (before == H_INIT) {
        in->state = H_ERROR;
    }
    return st;
}

static fmi2Status do_terminate(Inst *in) {
    fmi2Status st = POST(in, api.Terminate(in->c), "Terminate",
                         in->state != H_STEP && in->state != H_ERROR);
    if (st <= fmi2Warning) in->state = H_TERMINATED;
    return st;
}

static fmi2Status do_reset(Inst *in) {
    fmi2Status st = POST(in, api.Reset(in->c), "Reset", 0);
    EXPECT(st <= fmi2Warning, "Reset failed in state %s", hstate_name[in->state]);
    if (st <= fmi2Warning) {
        in->state = H_INSTANTIATED;
        in->time = 0.0;
    }
    return st;
}

static fmi2Status do_step(Inst *in, double cp, double h) {
    const double tol = 1e-6 * (1.0 + fabs(in->time));
    int bad_args = !isfinite(cp) || !(h > 0.0) || !isfinite(h) || !isfinite(cp + h);
    /* once the FMU's time is not finite there is no valid communication point left */
    int wrong_point = !isfinite(in->time) || fabs(cp - in->time) > tol;
    HState before = in->state;
    char what[96];
    fmi2Status st;
    snprintf(what, sizeof what, "DoStep(%.17g, %.17g) at %.17g", cp, h, in->time);
    st = POST(in, api.DoStep(in->c, cp, h, fmi2False), what,
              in->state != H_STEP || bad_args || wrong_point);
    if (st <= fmi2Warning) {
        steps_ok++;
        in->time = cp + h;
        EXPECT(isfinite(in->time), "%s succeeded, so the FMU is now at t = %g", what, in->time);
        read_all(in, 1);
    } else if (before == H_STEP) {
        in->state = H_ERROR;
    }
    return st;
}

/* Reset and initialize with the current parameters; returns 1 when in stepComplete. */
static int to_stepping(Inst *in) {
    if (do_reset(in) > fmi2Warning) return 0;
    if (do_setup(in, 0.0, fmi2False, 0.0) > fmi2Warning) return 0;
    if (do_enter(in) > fmi2Warning) return 0;
    return do_exit(in) <= fmi2Warning;
}

/* Steps the communication step size that every block accepts with default parameters. */
#define GOOD_STEP 0.01

/* ------------------------------------------------------- get/set with checks --- */

/* Set nvr random variables of type `type` ('r', 'i', 'b'); bad value references and NULL
 * arrays sometimes. */
static void random_set(Inst *in, char type) {
    const size_t n = count_of(type);
    size_t nvr = rnd(8) == 0 ? 0 : 1 + rnd(4), k;
    fmi2ValueReference *vr = xmalloc(nvr * sizeof *vr);
    fmi2Real *rv = xmalloc(nvr * sizeof *rv);
    fmi2Integer *iv = xmalloc(nvr * sizeof *iv);
    fmi2Boolean *bv = xmalloc(nvr * sizeof *bv);
    int must = 0, null_vr = rnd(40) == 0, null_values = rnd(40) == 0, only_params = rnd(3) == 0;
    fmi2Status st;
    for (k = 0; k < nvr; k++) {
        unsigned pick = rnd(30);
        if (pick == 0) vr[k] = (fmi2ValueReference)n;
        else if (pick == 1) vr[k] = UINT_MAX;
        else if (pick == 2) vr[k] = (fmi2ValueReference)(n + rnd(1000));
        else vr[k] = n > 0 ? (fmi2ValueReference)rnd((unsigned)n) : 0;
        if (only_params && n > 0 && vr[k] < n) { /* bias towards parameters */
            size_t j;
            for (j = 0; j < n; j++) {
                fmi2ValueReference cand = (fmi2ValueReference)((vr[k] + j) % n);
                if (causality(type, cand) == 'p') {
                    vr[k] = cand;
                    break;
                }
            }
        }
        rv[k] = random_real(in, vr[k]);
        iv[k] = random_integer(in, vr[k]);
        bv[k] = random_boolean();
        if (vr[k] >= n || !settable(causality(type, vr[k]), in->state)) must = 1;
        if (type == 'r' && !isfinite(rv[k])) must = 1;
    }
    if (in->state != H_INSTANTIATED && in->state != H_INIT && in->state != H_STEP) must = 1;
    if (nvr > 0 && (null_vr || null_values)) must = 1;
    if (nvr == 0) must = in->state == H_TERMINATED || in->state == H_ERROR;
    {
        const fmi2ValueReference *pv = null_vr ? NULL : vr;
        if (type == 'r')
            st = POST(in, api.SetReal(in->c, pv, nvr, null_values ? NULL : rv), "SetReal", must);
        else if (type == 'i')
            st = POST(in, api.SetInteger(in->c, pv, nvr, null_values ? NULL : iv), "SetInteger",
                      must);
        else
            st = POST(in, api.SetBoolean(in->c, pv, nvr, null_values ? NULL : bv), "SetBoolean",
                      must);
    }
    /* Read back what was stored where reading cannot recompute anything. */
    if (st <= fmi2Warning && nvr > 0 && !null_vr && !null_values &&
        in->state == H_STEP) {
        for (k = 0; k < nvr; k++) {
            fmi2Real r = 0.0;
            fmi2Integer i = 0;
            fmi2Boolean b = 0;
            size_t later;
            int overwritten = 0;
            for (later = k + 1; later < nvr; later++) overwritten |= vr[later] == vr[k];
            if (overwritten) continue;
            if (type == 'r') {
                POST(in, api.GetReal(in->c, &vr[k], 1, &r), "GetReal(read back)", 0);
                EXPECT(r == rv[k], "Real %u set to %.17g reads back %.17g", vr[k], rv[k], r);
            } else if (type == 'i') {
                POST(in, api.GetInteger(in->c, &vr[k], 1, &i), "GetInteger(read back)", 0);
                EXPECT(i == iv[k], "Integer %u set to %d reads back %d", vr[k], iv[k], i);
            } else {
                POST(in, api.GetBoolean(in->c, &vr[k], 1, &b), "GetBoolean(read back)", 0);
                EXPECT(b == (bv[k] ? fmi2True : fmi2False), "Boolean %u set to %d reads back %d",
                       vr[k], bv[k], b);
            }
        }
    }
    free(vr);
    free(rv);
    free(iv);
    free(bv);
}

static void random_get(Inst *in, char type) {
    const size_t n = count_of(type);
    size_t nvr = rnd(8) == 0 ? 0 : 1 + rnd(5), k;
    fmi2ValueReference *vr = xmalloc(nvr * sizeof *vr);
    void *values = xmalloc(nvr * (type == 'r' ? sizeof(fmi2Real) : sizeof(fmi2Integer)));
    int bad = 0, null_vr = rnd(40) == 0, null_values = rnd(40) == 0;
    fmi2Status st;
    for (k = 0; k < nvr; k++) {
        vr[k] = rnd(25) == 0 ? (fmi2ValueReference)(n + rnd(3)) :
                n > 0 ? (fmi2ValueReference)rnd((unsigned)n) : 0;
        if (vr[k] >= n) bad = 1;
    }
    if (nvr > 0 && (null_vr || null_values)) bad = 1;
    if (!gettable(in->state)) bad = 1;
    {
        const fmi2ValueReference *pv = null_vr ? NULL : vr;
        void *pval = null_values ? NULL : values;
        if (type == 'r') st = POST(in, api.GetReal(in->c, pv, nvr, pval), "GetReal", bad);
        else if (type == 'i')
            st = POST(in, api.GetInteger(in->c, pv, nvr, pval), "GetInteger", bad);
        else st = POST(in, api.GetBoolean(in->c, pv, nvr, pval), "GetBoolean", bad);
    }
    if (st <= fmi2Warning) {
        unsigned long nonfinite = 0;
        for (k = 0; k < nvr; k++) {
            if (type == 'r') nonfinite += !isfinite(((fmi2Real *)values)[k]);
            else if (type == 'i') nonfinite += ((fmi2Integer *)values)[k] == INT_MIN;
            else
                EXPECT(((fmi2Boolean *)values)[k] == 0 || ((fmi2Boolean *)values)[k] == 1,
                       "Boolean read as %d", ((fmi2Boolean *)values)[k]);
        }
        if (nonfinite > nvr) fputc('?', stderr);
    } else if (!bad && (in->state == H_INIT || in->state == H_STEP)) {
        in->state = H_ERROR; /* the outputs could not be computed: bad parameters */
    }
    free(vr);
    free(values);
}

/* ---------------------------------------------------------------- FMU states --- */

#define N_SLOTS 4
typedef struct {
    fmi2FMUstate s;
    HState state;
    double time;
} Slot;
static Slot slots[N_SLOTS];
static fmi2Byte *blob;
static size_t blob_size;
static HState blob_state;
static double blob_time;

static void random_state_op(Inst *in) {
    Slot *slot = &slots[rnd(N_SLOTS)];
    fmi2Status st;
    size_t size = 0;
    switch (rnd(8)) {
    case 0: case 1: /* get, into a new state or over an existing one */
        st = POST(in, api.GetFMUstate(in->c, &slot->s), "GetFMUstate", 0);
        if (st <= fmi2Warning) {
            EXPECT(slot->s != NULL, "GetFMUstate succeeded but gave NULL");
            slot->state = in->state;
            slot->time = in->time;
        }
        break;
    case 2: /* restore */
        st = POST(in, api.SetFMUstate(in->c, slot->s), "SetFMUstate", slot->s == NULL);
        if (st <= fmi2Warning) {
            in->state = slot->state;
            in->time = slot->time;
            states_restored++;
        }
        break;
    case 3: /* free; freeing a NULL state (already freed) is a no-op */
        st = POST(in, api.FreeFMUstate(in->c, &slot->s), "FreeFMUstate", 0);
        EXPECT(st <= fmi2Warning, "FreeFMUstate of a valid or NULL state failed");
        EXPECT(slot->s == NULL, "FreeFMUstate left the pointer set");
        break;
    case 4: /* serialize, sometimes into a too small buffer */
        st = POST(in, api.SerializedFMUstateSize(in->c, slot->s, &size),
                  "SerializedFMUstateSize", slot->s == NULL);
        if (st <= fmi2Warning) {
            unsigned kind = rnd(4); /* 0: too small, 1: larger than needed, else exact */
            size_t n = kind == 0 ? size - 1 - rnd((unsigned)size) % size :
                       kind == 1 ? size + 1 + rnd(64) : size;
            fmi2Byte *b = xmalloc(n);
            st = POST(in, api.SerializeFMUstate(in->c, slot->s, b, n), "SerializeFMUstate",
                      kind == 0);
            if (st <= fmi2Warning && kind != 0) {
                free(blob);
                blob = b;
                blob_size = size;
                blob_state = slot->state;
                blob_time = slot->time;
            } else {
                free(b);
            }
        }
        break;
    case 5: /* deserialize the last blob into a new or an existing state */
        if (blob != NULL) {
            st = POST(in, api.DeSerializeFMUstate(in->c, blob, blob_size, &slot->s),
                      "DeSerializeFMUstate", 0);
            EXPECT(st <= fmi2Warning, "DeSerializeFMUstate of a serialized state failed");
            if (st <= fmi2Warning) {
                slot->state = blob_state;
                slot->time = blob_time;
            }
        }
        break;
    case 6: /* deserialize garbage or a wrong size */
        if (blob != NULL) {
            size_t n = blob_size + (rnd(2) ? 1 : 0) - (rnd(2) ? 2 : 0), k;
            fmi2Byte *g = xmalloc(n);
            fmi2FMUstate before = slot->s;
            for (k = 0; k < n; k++) g[k] = (fmi2Byte)(rnd(3) == 0 ? 0 : rnd(256));
            if (rnd(2) && n == blob_size) {
                memcpy(g, blob, n);
                g[rnd(4)] ^= (fmi2Byte)(1 + rnd(255)); /* corrupt the leading magic */
            }
            POST(in, api.DeSerializeFMUstate(in->c, g, n, &slot->s), "DeSerializeFMUstate(bad)",
                 1);
            EXPECT(slot->s == before, "a refused DeSerializeFMUstate changed the pointer");
            free(g);
        }
        break;
    default: /* NULL pointers */
        POST(in, api.GetFMUstate(in->c, NULL), "GetFMUstate(NULL)", 1);
        POST(in, api.FreeFMUstate(in->c, NULL), "FreeFMUstate(NULL)", 1);
        POST(in, api.SerializedFMUstateSize(in->c, slot->s, NULL), "SerializedSize(NULL)", 1);
        POST(in, api.SerializeFMUstate(in->c, slot->s, NULL, 16), "Serialize(NULL)", 1);
        POST(in, api.DeSerializeFMUstate(in->c, NULL, 16, &slot->s), "DeSerialize(NULL)", 1);
        break;
    }
}

/* ------------------------------------------------------------- odds and ends --- */

static void misc_calls(Inst *in) {
    fmi2Status s = fmi2OK;
    fmi2Real r = 0.0, dv[2] = {1.0, 2.0}, out[2];
    fmi2Integer i = 0, order[1] = {1};
    fmi2Boolean b = 0;
    fmi2String str = NULL, strs[1] = {"x"}, cats[2] = {"logStatusError", "logInfo"};
    fmi2ValueReference vr[2] = {0, 0};
    fmi2Status st;
    switch (rnd(10)) {
    case 0:
        st = POST(in, api.GetRealStatus(in->c, fmi2LastSuccessfulTime, &r), "GetRealStatus", 0);
        if (st <= fmi2Warning && in->state != H_ERROR) /* a failed step may have moved it */
            EXPECT(r == in->time || (isnan(r) && isnan(in->time)),
                   "fmi2LastSuccessfulTime is %.17g, expected %.17g", r, in->time);
        POST(in, api.GetRealStatus(in->c, fmi2DoStepStatus, &r), "GetRealStatus(kind)", 0);
        POST(in, api.GetRealStatus(in->c, fmi2LastSuccessfulTime, NULL), "GetRealStatus(NULL)",
             1);
        break;
    case 1:
        POST(in, api.GetStatus(in->c, fmi2DoStepStatus, &s), "GetStatus", 0);
        POST(in, api.GetIntegerStatus(in->c, fmi2DoStepStatus, &i), "GetIntegerStatus", 0);
        POST(in, api.GetBooleanStatus(in->c, fmi2Terminated, &b), "GetBooleanStatus", 0);
        POST(in, api.GetStringStatus(in->c, fmi2PendingStatus, &str), "GetStringStatus", 0);
        POST(in, api.GetStatus(in->c, fmi2DoStepStatus, NULL), "GetStatus(NULL)", 0);
        break;
    case 2:
        /* no doStep returned fmi2Pending, so there is nothing to cancel */
        POST(in, api.CancelStep(in->c), "CancelStep", 1);
        break;
    case 3:
        POST(in, api.SetDebugLogging(in->c, rnd(2) ? fmi2True : fmi2False, 2, cats),
             "SetDebugLogging", 0);
        POST(in, api.SetDebugLogging(in->c, fmi2True, 0, NULL), "SetDebugLogging(none)", 0);
        POST(in, api.SetDebugLogging(in->c, fmi2True, 3, NULL), "SetDebugLogging(NULL)", 1);
        break;
    case 4:
        /* providesDirectionalDerivative is false: any answer but a crash is fine */
        POST(in, api.GetDirectionalDerivative(in->c, vr, 1, vr, 1, dv, out),
             "GetDirectionalDerivative", 0);
        POST(in, api.GetDirectionalDerivative(in->c, NULL, 0, NULL, 0, NULL, NULL),
             "GetDirectionalDerivative(0)", 0);
        break;
    case 5:
        /* canInterpolateInputs is false, maxOutputDerivativeOrder is 0 */
        POST(in, api.SetRealInputDerivatives(in->c, vr, 1, order, dv), "SetRealInputDerivatives",
             1);
        POST(in, api.GetRealOutputDerivatives(in->c, vr, 1, order, out),
             "GetRealOutputDerivatives", 1);
        POST(in, api.SetRealInputDerivatives(in->c, NULL, 0, NULL, NULL),
             "SetRealInputDerivatives(0)", 0);
        POST(in, api.GetRealOutputDerivatives(in->c, NULL, 0, NULL, NULL),
             "GetRealOutputDerivatives(0)", 0);
        break;
    case 6:
        /* the FMUs have no String variables */
        POST(in, api.GetString(in->c, vr, 1, &str), "GetString", 1);
        POST(in, api.SetString(in->c, vr, 1, strs), "SetString", 1);
        POST(in, api.GetString(in->c, NULL, 0, NULL), "GetString(0)", 0);
        POST(in, api.SetString(in->c, NULL, 0, NULL), "SetString(0)",
             in->state == H_TERMINATED || in->state == H_ERROR);
        break;
    default:
        read_all(in, 0);
        break;
    }
}

/* ------------------------------------------------------------ fixed sequence --- */

static fmi2Status null_component_calls(void) {
    fmi2Real r = 0.0, rv[1] = {0.0};
    fmi2Integer iv[1] = {0};
    fmi2Boolean bv[1] = {0};
    fmi2String sv[1] = {NULL};
    fmi2ValueReference vr[1] = {0};
    fmi2FMUstate s = NULL;
    fmi2Byte bytes[8] = {0};
    fmi2Status status = fmi2OK;
    size_t size = 0;
    Inst *none = NULL;
    POST(none, api.SetDebugLogging(NULL, fmi2True, 0, NULL), "SetDebugLogging(NULL c)", 1);
    POST(none, api.SetupExperiment(NULL, fmi2False, 0, 0, fmi2False, 0), "Setup(NULL c)", 1);
    POST(none, api.EnterInitializationMode(NULL), "Enter(NULL c)", 1);
    POST(none, api.ExitInitializationMode(NULL), "Exit(NULL c)", 1);
    POST(none, api.Terminate(NULL), "Terminate(NULL c)", 1);
    POST(none, api.Reset(NULL), "Reset(NULL c)", 1);
    POST(none, api.GetReal(NULL, vr, 1, rv), "GetReal(NULL c)", 1);
    POST(none, api.GetInteger(NULL, vr, 1, iv), "GetInteger(NULL c)", 1);
    POST(none, api.GetBoolean(NULL, vr, 1, bv), "GetBoolean(NULL c)", 1);
    POST(none, api.GetString(NULL, vr, 1, sv), "GetString(NULL c)", 1);
    POST(none, api.SetReal(NULL, vr, 1, rv), "SetReal(NULL c)", 1);
    POST(none, api.SetInteger(NULL, vr, 1, iv), "SetInteger(NULL c)", 1);
    POST(none, api.SetBoolean(NULL, vr, 1, bv), "SetBoolean(NULL c)", 1);
    POST(none, api.SetString(NULL, vr, 1, sv), "SetString(NULL c)", 1);
    POST(none, api.GetFMUstate(NULL, &s), "GetFMUstate(NULL c)", 1);
    POST(none, api.SetFMUstate(NULL, s), "SetFMUstate(NULL c)", 1);
    POST(none, api.FreeFMUstate(NULL, &s), "FreeFMUstate(NULL c)", 1);
    POST(none, api.SerializedFMUstateSize(NULL, s, &size), "SerializedSize(NULL c)", 1);
    POST(none, api.SerializeFMUstate(NULL, s, bytes, sizeof bytes), "Serialize(NULL c)", 1);
    POST(none, api.DeSerializeFMUstate(NULL, bytes, sizeof bytes, &s), "DeSerialize(NULL c)",
         1);
    POST(none, api.GetDirectionalDerivative(NULL, vr, 1, vr, 1, rv, rv), "GetDD(NULL c)", 1);
    POST(none, api.SetRealInputDerivatives(NULL, vr, 1, iv, rv), "SetRID(NULL c)", 1);
    POST(none, api.GetRealOutputDerivatives(NULL, vr, 1, iv, rv), "GetROD(NULL c)", 1);
    POST(none, api.DoStep(NULL, 0.0, GOOD_STEP, fmi2False), "DoStep(NULL c)", 1);
    POST(none, api.CancelStep(NULL), "CancelStep(NULL c)", 1);
    POST(none, api.GetStatus(NULL, fmi2DoStepStatus, &status), "GetStatus(NULL c)", 1);
    POST(none, api.GetRealStatus(NULL, fmi2LastSuccessfulTime, &r), "GetRealStatus(NULL c)", 1);
    POST(none, api.GetIntegerStatus(NULL, fmi2DoStepStatus, iv), "GetIntStatus(NULL c)", 1);
    POST(none, api.GetBooleanStatus(NULL, fmi2Terminated, bv), "GetBoolStatus(NULL c)", 1);
    POST(none, api.GetStringStatus(NULL, fmi2PendingStatus, sv), "GetStrStatus(NULL c)", 1);
    api.FreeInstance(NULL);
    calls++;
    EXPECT(s == NULL, "a call with a NULL instance set the FMU state pointer");
    return status;
}

/* fmi2Instantiate with these arguments must return NULL and log why. */
static void refused_with_log(LogEnv *env, fmi2CallbackFunctions *cb, fmi2Type type,
                             fmi2String id, const char *what) {
    unsigned long before = env->messages;
    fmi2Component c = api.Instantiate("bad", type, id, "", cb, fmi2False, fmi2False);
    calls++;
    EXPECT(c == NULL, "fmi2Instantiate %s returned an instance", what);
    EXPECT(env->messages > before, "fmi2Instantiate %s logged nothing", what);
    if (c != NULL) api.FreeInstance(c);
}

static void bad_instantiations(void) {
    LogEnv env;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    memset(&env, 0, sizeof env);
    snprintf(env.name, sizeof env.name, "bad");
    cb.componentEnvironment = &env;

    c = api.Instantiate("bad", fmi2CoSimulation, guid, "", NULL, fmi2False, fmi2False);
    calls++;
    EXPECT(c == NULL, "fmi2Instantiate without callbacks returned an instance");
    if (c != NULL) api.FreeInstance(c);

    refused_with_log(&env, &cb, fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}",
                     "with a wrong GUID");
    refused_with_log(&env, &cb, fmi2CoSimulation, NULL, "with a NULL GUID");
    refused_with_log(&env, &cb, fmi2ModelExchange, guid, "for model exchange");

    c = api.Instantiate("bad", (fmi2Type)7, guid, "", &cb, fmi2False, fmi2False);
    calls++;
    EXPECT(c == NULL, "fmi2Instantiate with fmuType 7 returned an instance");
    if (c != NULL) api.FreeInstance(c);

    /* a NULL instance name and resource location are tolerated or refused, never a crash
     * (an FMU that logs why it refuses names the instance "") */
    env.name[0] = '\0';
    c = api.Instantiate(NULL, fmi2CoSimulation, guid, NULL, &cb, fmi2False, fmi2False);
    calls++;
    if (c != NULL) api.FreeInstance(c);
}

/* Every Real set to each non-finite value, every computed variable set to a finite one,
 * every parameter after initialization: all refused, and a refused set changes nothing. */
static void per_variable_checks(Inst *in) {
    static const double nonfinite[3] = {NAN, INFINITY, -INFINITY};
    fmi2ValueReference vr, pair[2];
    fmi2Real value, values[2], back = 0.0;
    fmi2Integer ivalue;
    fmi2Boolean bvalue;
    size_t k;
    for (vr = 0; vr < n_r; vr++) {
        for (k = 0; k < 3; k++)
            POST(in, api.SetReal(in->c, &vr, 1, &nonfinite[k]), "SetReal(non-finite)", 1);
        value = in->start_r[vr];
        POST(in, api.SetReal(in->c, &vr, 1, &value), "SetReal(start)",
             !settable(caus_r[vr], in->state));
    }
    for (vr = 0; vr < n_i; vr++) {
        ivalue = in->start_i[vr];
        POST(in, api.SetInteger(in->c, &vr, 1, &ivalue), "SetInteger(start)",
             !settable(caus_i[vr], in->state));
    }
    for (vr = 0; vr < n_b; vr++) {
        bvalue = fmi2False;
        POST(in, api.GetBoolean(in->c, &vr, 1, &bvalue), "GetBoolean", !gettable(in->state));
        POST(in, api.SetBoolean(in->c, &vr, 1, &bvalue), "SetBoolean(same)",
             !settable(caus_b[vr], in->state));
    }
    /* a good element followed by a bad one: nothing is stored */
    for (vr = 0; vr < n_r; vr++) {
        if (!settable(caus_r[vr], in->state)) continue;
        pair[0] = vr;
        pair[1] = vr;
        values[0] = in->start_r[vr] + 1.0;
        values[1] = NAN;
        POST(in, api.SetReal(in->c, pair, 2, values), "SetReal(good, NaN)", 1);
        pair[1] = (fmi2ValueReference)n_r;
        POST(in, api.SetReal(in->c, pair, 2, values), "SetReal(good, unknown vr)", 1);
        if (!gettable(in->state)) break;
        POST(in, api.GetReal(in->c, &vr, 1, &back), "GetReal", 0);
        EXPECT(back == in->start_r[vr], "a refused SetReal changed Real %u to %.17g", vr, back);
        break;
    }
}

static void bad_argument_calls(Inst *in) {
    fmi2ValueReference vr[2] = {0, 0}, bad[1];
    fmi2Real rv[2] = {0.0, 0.0};
    fmi2Integer iv[2] = {0, 0};
    fmi2Boolean bv[2] = {0, 0};
    POST(in, api.GetReal(in->c, NULL, 0, NULL), "GetReal(nvr = 0)", !gettable(in->state));
    POST(in, api.SetReal(in->c, NULL, 0, NULL), "SetReal(nvr = 0)",
         in->state == H_TERMINATED || in->state == H_ERROR);
    POST(in, api.GetReal(in->c, NULL, 1, rv), "GetReal(NULL vr)", 1);
    POST(in, api.GetReal(in->c, vr, 1, NULL), "GetReal(NULL values)", 1);
    POST(in, api.GetInteger(in->c, NULL, 2, iv), "GetInteger(NULL vr)", 1);
    POST(in, api.GetInteger(in->c, vr, 2, NULL), "GetInteger(NULL values)", 1);
    POST(in, api.GetBoolean(in->c, NULL, 1, bv), "GetBoolean(NULL vr)", 1);
    POST(in, api.GetBoolean(in->c, vr, 1, NULL), "GetBoolean(NULL values)", 1);
    POST(in, api.SetReal(in->c, NULL, 1, rv), "SetReal(NULL vr)", 1);
    POST(in, api.SetReal(in->c, vr, 1, NULL), "SetReal(NULL values)", 1);
    POST(in, api.SetInteger(in->c, NULL, 1, iv), "SetInteger(NULL vr)", 1);
    POST(in, api.SetInteger(in->c, vr, 1, NULL), "SetInteger(NULL values)", 1);
    POST(in, api.SetBoolean(in->c, NULL, 1, bv), "SetBoolean(NULL vr)", 1);
    POST(in, api.SetBoolean(in->c, vr, 1, NULL), "SetBoolean(NULL values)", 1);
    bad[0] = (fmi2ValueReference)n_r;
    POST(in, api.GetReal(in->c, bad, 1, rv), "GetReal(vr = n)", 1);
    POST(in, api.SetReal(in->c, bad, 1, rv), "SetReal(vr = n)", 1);
    bad[0] = (fmi2ValueReference)n_i;
    POST(in, api.GetInteger(in->c, bad, 1, iv), "GetInteger(vr = n)", 1);
    POST(in, api.SetInteger(in->c, bad, 1, iv), "SetInteger(vr = n)", 1);
    bad[0] = (fmi2ValueReference)n_b;
    POST(in, api.GetBoolean(in->c, bad, 1, bv), "GetBoolean(vr = n)", 1);
    POST(in, api.SetBoolean(in->c, bad, 1, bv), "SetBoolean(vr = n)", 1);
    bad[0] = UINT_MAX;
    POST(in, api.GetReal(in->c, bad, 1, rv), "GetReal(vr = UINT_MAX)", 1);
    POST(in, api.SetInteger(in->c, bad, 1, iv), "SetInteger(vr = UINT_MAX)", 1);
    POST(in, api.GetBoolean(in->c, bad, 1, bv), "GetBoolean(vr = UINT_MAX)", 1);
}

static void fmu_state_sequence(Inst *a, Inst *b) {
    fmi2FMUstate s = NULL, t = NULL;
    size_t size = 0, k;
    fmi2Byte *bytes, *garbage;
    fmi2Real before[1], after[1];
    fmi2ValueReference out_vr = 0;
    double t_saved;
    int have_out = 0;
    for (k = 0; k < n_r; k++)
        if (caus_r[k] == 'o') {
            out_vr = (fmi2ValueReference)k;
            have_out = 1;
            break;
        }
    if (!to_stepping(a)) {
        VIOLATION("cannot initialize with default parameters");
        return;
    }
    EXPECT(do_step(a, a->time, GOOD_STEP) <= fmi2Warning, "a good doStep failed");
    POST(a, api.GetFMUstate(a->c, &s), "GetFMUstate", 0);
    EXPECT(s != NULL, "GetFMUstate gave no state");
    if (s == NULL) return;
    POST(a, api.GetFMUstate(a->c, &s), "GetFMUstate(reuse)", 0);
    t_saved = a->time;
    EXPECT(do_step(a, a->time, GOOD_STEP) <= fmi2Warning, "a good doStep failed");
    if (have_out) POST(a, api.GetReal(a->c, &out_vr, 1, before), "GetReal(output)", 0);
    /* restore, and the same step gives the same output */
    EXPECT(POST(a, api.SetFMUstate(a->c, s), "SetFMUstate", 0) <= fmi2Warning,
           "SetFMUstate failed");
    a->time = t_saved;
    a->state = H_STEP;
    EXPECT(do_step(a, t_saved, GOOD_STEP) <= fmi2Warning, "doStep after SetFMUstate failed");
    if (have_out) {
        POST(a, api.GetReal(a->c, &out_vr, 1, after), "GetReal(output)", 0);
        EXPECT(before[0] == after[0], "a restored state steps to %.17g, not %.17g", after[0],
               before[0]);
    }
    POST(a, api.SetFMUstate(a->c, NULL), "SetFMUstate(NULL)", 1);

    /* sizes and serialization */
    POST(a, api.SerializedFMUstateSize(a->c, s, &size), "SerializedFMUstateSize", 0);
    EXPECT(size > 0, "serialized size is 0");
    if (size == 0) size = 1;
    POST(a, api.SerializedFMUstateSize(a->c, NULL, &size), "SerializedSize(NULL state)", 1);
    POST(a, api.SerializedFMUstateSize(a->c, s, NULL), "SerializedSize(NULL size)", 1);
    bytes = xmalloc(size);
    garbage = xmalloc(size + 1);
    POST(a, api.SerializeFMUstate(a->c, s, bytes, size - 1), "Serialize(size - 1)", 1);
    POST(a, api.SerializeFMUstate(a->c, s, bytes, 0), "Serialize(size 0)", 1);
    POST(a, api.SerializeFMUstate(a->c, s, NULL, size), "Serialize(NULL buffer)", 1);
    POST(a, api.SerializeFMUstate(a->c, NULL, bytes, size), "Serialize(NULL state)", 1);
    EXPECT(POST(a, api.SerializeFMUstate(a->c, s, bytes, size), "Serialize", 0) <= fmi2Warning,
           "SerializeFMUstate failed");
    /* a larger buffer than needed is the caller's business; the FMU writes only its part */
    POST(a, api.SerializeFMUstate(a->c, s, garbage, size + 1), "Serialize(size + 1)", 0);
    POST(a, api.DeSerializeFMUstate(a->c, bytes, size - 1, &t), "DeSerialize(size - 1)", 1);
    POST(a, api.DeSerializeFMUstate(a->c, bytes, 0, &t), "DeSerialize(size 0)", 1);
    memcpy(garbage, bytes, size);
    garbage[size] = 0x5a;
    POST(a, api.DeSerializeFMUstate(a->c, garbage, size + 1, &t), "DeSerialize(size + 1)", 1);
    for (k = 0; k < size; k++) garbage[k] = (fmi2Byte)rnd(256);
    POST(a, api.DeSerializeFMUstate(a->c, garbage, size, &t), "DeSerialize(garbage)", 1);
    memset(garbage, 0, size);
    POST(a, api.DeSerializeFMUstate(a->c, garbage, size, &t), "DeSerialize(zeros)", 1);
    memcpy(garbage, bytes, size);
    garbage[0] ^= 0xff;
    POST(a, api.DeSerializeFMUstate(a->c, garbage, size, &t), "DeSerialize(bad magic)", 1);
    POST(a, api.DeSerializeFMUstate(a->c, bytes, size, NULL), "DeSerialize(NULL out)", 1);
    EXPECT(t == NULL, "a refused DeSerializeFMUstate set the state pointer");
    EXPECT(POST(a, api.DeSerializeFMUstate(a->c, bytes, size, &t), "DeSerialize", 0) <=
           fmi2Warning, "DeSerializeFMUstate failed");
    EXPECT(POST(a, api.DeSerializeFMUstate(a->c, bytes, size, &t), "DeSerialize(reuse)", 0) <=
           fmi2Warning, "DeSerializeFMUstate into an existing state failed");
    /* a state of instance a restored into instance b of the same model */
    EXPECT(POST(b, api.SetFMUstate(b->c, t), "SetFMUstate(other instance)", 0) <= fmi2Warning,
           "SetFMUstate from another instance failed");
    b->state = H_STEP;
    b->time = t_saved;
    EXPECT(do_step(b, t_saved, GOOD_STEP) <= fmi2Warning, "doStep after a copied state failed");

    /* free, then free the same variable again: it is NULL by then */
    EXPECT(POST(a, api.FreeFMUstate(a->c, &s), "FreeFMUstate", 0) <= fmi2Warning,
           "FreeFMUstate failed");
    EXPECT(s == NULL, "FreeFMUstate did not set the pointer to NULL");
    EXPECT(POST(a, api.FreeFMUstate(a->c, &s), "FreeFMUstate(again)", 0) <= fmi2Warning,
           "FreeFMUstate of NULL failed");
    POST(a, api.FreeFMUstate(a->c, NULL), "FreeFMUstate(NULL)", 1);
    POST(a, api.SetFMUstate(a->c, s), "SetFMUstate(freed)", 1);
    POST(a, api.SerializedFMUstateSize(a->c, s, &size), "SerializedSize(freed)", 1);
    POST(b, api.FreeFMUstate(b->c, &t), "FreeFMUstate(by other instance)", 0);
    EXPECT(t == NULL, "FreeFMUstate did not set the pointer to NULL");
    free(bytes);
    free(garbage);
}

static void step_argument_checks(Inst *in) {
    static const double bad_h[] = {NAN, INFINITY, -INFINITY, -GOOD_STEP, 0.0, -0.0, -DBL_MIN};
    static const double bad_cp[] = {NAN, INFINITY, -INFINITY};
    size_t k;
    for (k = 0; k < sizeof bad_h / sizeof bad_h[0]; k++) {
        if (!to_stepping(in)) return;
        do_step(in, in->time, bad_h[k]);
    }
    for (k = 0; k < sizeof bad_cp / sizeof bad_cp[0]; k++) {
        if (!to_stepping(in)) return;
        do_step(in, bad_cp[k], GOOD_STEP);
    }
    /* the wrong communication point, ahead and behind */
    if (!to_stepping(in)) return;
    do_step(in, in->time + 1.0, GOOD_STEP);
    if (!to_stepping(in)) return;
    do_step(in, in->time, GOOD_STEP);
    do_step(in, in->time - GOOD_STEP, GOOD_STEP);
    /* a step so large that the end time overflows to infinity, then any finite point */
    if (!to_stepping(in)) return;
    if (do_step(in, in->time, DBL_MAX) <= fmi2Warning && in->state == H_STEP)
        do_step(in, in->time, DBL_MAX);
    if (in->state == H_STEP) do_step(in, 1.0, GOOD_STEP);
    if (in->state == H_STEP) do_step(in, 0.0, GOOD_STEP);
}

/* Calls on an instance the host has freed already (its pointer kept): each must return
 * fmi2Error without reading the freed memory, which valgrind would report; fmi2FreeInstance
 * again must do nothing. A pointer that was never an instance is refused the same way. */
static void freed_instance_calls(void) {
    Inst gone;
    fmi2Component stale;
    fmi2ValueReference vr[1] = {0};
    fmi2Real rv[1] = {0.0};
    double not_an_instance[64] = {0.0};
    Inst *none = NULL;
    if (!instantiate(&gone, "gone", 1)) return;
    stale = gone.c;
    free_instance(&gone);
    POST(none, api.DoStep(stale, 0.0, GOOD_STEP, fmi2False), "DoStep(freed c)", 1);
    POST(none, api.GetReal(stale, vr, 1, rv), "GetReal(freed c)", 1);
    POST(none, api.SetReal(stale, vr, 1, rv), "SetReal(freed c)", 1);
    POST(none, api.Terminate(stale), "Terminate(freed c)", 1);
    api.FreeInstance(stale);
    calls++;
    POST(none, api.DoStep((fmi2Component)not_an_instance, 0.0, GOOD_STEP, fmi2False),
         "DoStep(not an instance)", 1);
    api.FreeInstance((fmi2Component)not_an_instance);
    calls++;
}

static void fixed_sequence(void) {
    Inst a, b, quiet;
    const char *platform = api.GetTypesPlatform(), *version = api.GetVersion();
    calls += 2;
    EXPECT(platform != NULL && strcmp(platform, fmi2TypesPlatform) == 0,
           "fmi2GetTypesPlatform is '%s'", platform != NULL ? platform : "(null)");
    EXPECT(version != NULL && strcmp(version, fmi2Version) == 0, "fmi2GetVersion is '%s'",
           version != NULL ? version : "(null)");
    null_component_calls();
    bad_instantiations();
    freed_instance_calls();
    if (!instantiate(&a, "a", 1) || !instantiate(&b, "b", 1)) exit(1);

    /* instantiated: nothing runs yet */
    do_step(&a, 0.0, GOOD_STEP);
    do_terminate(&a);
    do_exit(&a);
    bad_argument_calls(&a);
    per_variable_checks(&a);
    misc_calls(&a);
    POST(&a, api.SetDebugLogging(a.c, fmi2True, 1, NULL), "SetDebugLogging(NULL)", 1);
    POST(&a, api.SetDebugLogging(a.c, fmi2True, 0, NULL), "SetDebugLogging", 0);

    /* setupExperiment refusals put the instance into the error state */
    do_setup(&a, NAN, 0, 0.0);
    do_enter(&a); /* error state */
    do_reset(&a);
    do_setup(&a, 1.0, 1, 0.5);
    do_reset(&a);
    do_setup(&a, INFINITY, 0, 0.0);
    do_reset(&a);
    do_setup(&a, 0.0, 1, NAN);
    do_reset(&a);

    /* initialization mode */
    do_setup(&a, 0.0, 0, 0.0);
    do_enter(&a);
    do_enter(&a);
    do_setup(&a, 0.0, 0, 0.0);
    do_step(&a, 0.0, GOOD_STEP);
    do_terminate(&a);
    per_variable_checks(&a);
    bad_argument_calls(&a);
    EXPECT(do_exit(&a) <= fmi2Warning, "exitInitializationMode with defaults failed");
    do_exit(&a);
    do_enter(&a);
    do_setup(&a, 0.0, 0, 0.0);

    /* stepping */
    per_variable_checks(&a);
    bad_argument_calls(&a);
    EXPECT(do_step(&a, a.time, GOOD_STEP) <= fmi2Warning, "doStep with defaults failed");
    EXPECT(do_step(&a, a.time, GOOD_STEP) <= fmi2Warning, "doStep with defaults failed");
    misc_calls(&a);

    /* terminated */
    EXPECT(do_terminate(&a) <= fmi2Warning, "terminate failed");
    do_terminate(&a);
    do_step(&a, a.time, GOOD_STEP);
    per_variable_checks(&a); /* setReal after terminate: refused */
    bad_argument_calls(&a);
    do_enter(&a);
    do_setup(&a, 0.0, 0, 0.0);
    read_all(&a, 0);
    do_reset(&a);

    step_argument_checks(&a);
    fmu_state_sequence(&a, &b);

    /* error state: refused doStep, then terminate and reset work */
    if (to_stepping(&a)) {
        do_step(&a, NAN, GOOD_STEP);
        do_step(&a, a.time, GOOD_STEP);
        per_variable_checks(&a);
        do_enter(&a);
        do_exit(&a);
        read_all(&a, 0);
        do_terminate(&a);
    }

    /* an instance without a logger must not crash on errors either */
    if (instantiate(&quiet, "quiet", 0)) {
        do_step(&quiet, 0.0, GOOD_STEP);
        bad_argument_calls(&quiet);
        per_variable_checks(&quiet);
        misc_calls(&quiet);
        do_setup(&quiet, NAN, 0, 0.0);
        do_reset(&quiet);
        free_instance(&quiet);
    }

    /* free instances in different states */
    free_instance(&a); /* terminated */
    free_instance(&b); /* error state after the copied-state step? stepComplete */
    if (instantiate(&a, "a", 1)) {
        do_setup(&a, 0.0, 0, 0.0);
        do_enter(&a);
        free_instance(&a); /* initialization mode */
    }
}

/* -------------------------------------------------------------- random phase --- */

static void random_phase(unsigned long ops) {
    Inst inst[2];
    int alive[2] = {0, 0};
    size_t k;
    static const double steps[] = {0.005, 1e-3, 1.0, 1e300, DBL_MAX, NAN, INFINITY,
                                   -INFINITY, -GOOD_STEP, 0.0, -0.0, 5e-324};
    memset(inst, 0, sizeof inst);
    for (op_index = 1; op_index <= ops; op_index++) {
        int which = (int)rnd(2);
        Inst *in = &inst[which];
        unsigned pick;
        if (!alive[which]) {
            char name[8];
            snprintf(name, sizeof name, "r%d", which);
            alive[which] = instantiate(in, name, 1);
            if (!alive[which]) return;
            continue;
        }
        pick = rnd(100);
        if ((in->state == H_ERROR || in->state == H_TERMINATED) && rnd(3) == 0) pick = 75;
        if (pick < 18) random_set(in, 'r');
        else if (pick < 24) random_set(in, 'i');
        else if (pick < 28) random_set(in, 'b');
        else if (pick < 36) random_get(in, (char)"rib"[rnd(3)]);
        else if (pick < 54) {
            double h = rnd(3) ? GOOD_STEP : steps[rnd(sizeof steps / sizeof steps[0])];
            double cp = in->time;
            unsigned c = rnd(20);
            if (c == 0) cp = NAN;
            else if (c == 1) cp = isfinite(in->time) ? in->time + 1.0 : 1.0;
            else if (c == 2) cp = -INFINITY;
            do_step(in, cp, h);
        } else if (pick < 58) do_setup(in, rnd(4) ? 0.0 : random_real(NULL, 0), rnd(2) == 0,
                                       rnd(2) ? 10.0 : random_real(NULL, 0));
        else if (pick < 63) do_enter(in);
        else if (pick < 68) do_exit(in);
        else if (pick < 71) do_terminate(in);
        else if (pick < 75) do_reset(in);
        else if (pick < 80) to_stepping(in);
        else if (pick < 90) random_state_op(in);
        else if (pick < 98) misc_calls(in);
        else {
            free_instance(in);
            alive[which] = 0;
        }
    }
    for (k = 0; k < 2; k++)
        if (alive[k]) free_instance(&inst[k]);
}

/* --------------------------------------------------------------------- main --- */

static const char *causality_arg(const char *arg, size_t *n) {
    size_t k;
    if (strcmp(arg, "-") == 0) {
        *n = 0;
        return "";
    }
    for (k = 0; arg[k] != '\0'; k++)
        if (strchr("pcio", arg[k]) == NULL) {
            fprintf(stderr, "bad causality letter '%c' in %s\n", arg[k], arg);
            exit(2);
        }
    *n = k;
    return arg;
}

int main(int argc, char **argv) {
    void *lib;
    unsigned long ops;
    size_t k;
    Inst closer;
    if (argc != 8) {
        fprintf(stderr, "usage: %s BINARY.so GUID SEED OPS RCAUS ICAUS BCAUS\n", argv[0]);
        return 2;
    }
    guid = argv[2];
    resources = getenv("FMI_ABUSE_RESOURCES");
    if (resources == NULL) resources = "file:///nonexistent";
    seed_rng(argv[3]);
    ops = strtoul(argv[4], NULL, 10);
    caus_r = causality_arg(argv[5], &n_r);
    caus_i = causality_arg(argv[6], &n_i);
    caus_b = causality_arg(argv[7], &n_b);
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
#define API_LOAD(name)                                                          \
    *(void **)(&api.name) = dlsym(lib, "fmi2" #name);                           \
    if (api.name == NULL) {                                                     \
        fprintf(stderr, "fmi2" #name " is not exported\n");                     \
        return 2;                                                               \
    }
    API_FUNCTIONS(API_LOAD)

    fixed_sequence();
    random_phase(ops);

    /* states left in the slots are freed through a fresh instance */
    if (instantiate(&closer, "closer", 1)) {
        for (k = 0; k < N_SLOTS; k++)
            if (slots[k].s != NULL)
                POST(&closer, api.FreeFMUstate(closer.c, &slots[k].s), "FreeFMUstate(slot)", 0);
        free_instance(&closer);
    }
    free(blob);
    dlclose(lib);

    printf("fmi_abuse: guid=%s calls=%lu ok=%lu warning=%lu discard=%lu error=%lu fatal=%lu "
           "pending=%lu must_fail=%lu inits=%lu steps=%lu restores=%lu logs=%lu "
           "violations=%lu\n",
           guid, calls, status_count[0], status_count[1], status_count[2], status_count[3],
           status_count[4], status_count[5], must_fail_checks, inits_ok, steps_ok,
           states_restored, log_messages, violations);
    return violations == 0 ? 0 : 1;
}
