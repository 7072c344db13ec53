/* Drives one FMI 3.0 co-simulation FMU binary through its entry points with bad arguments,
 * calls out of order, wrong array sizes and random finite and non-finite values, and checks
 * the FMU's side of the contract; the FMI 3.0 counterpart of fmi_abuse.c. Meant to run under
 * valgrind, which catches the memory errors.
 *
 *   fmi3_abuse BINARY.so TOKEN SEED OPS VARIABLES
 *
 * VARIABLES describes the variables of value references 1, 2, ... (0 is time), comma
 * separated, each as TYPE CAUSALITY SIZE: TYPE F Float64, I Int32, E Enumeration (Int64),
 * U UInt64, B Boolean; CAUSALITY p parameter, s structural parameter, c calculated
 * parameter, i input, o output; SIZE the number of elements, h for the arrays sized by the
 * (one) structural parameter, whose own SIZE is its start value (also its max). Example:
 * "Fp1,Us100,Fih,Fo1".
 *
 * Checked for every call: the status is a valid fmi3Status; a call that FMI 3.0 (or the
 * glue's documented rules) does not allow returns fmi3Error; an fmi3Error comes with at
 * least one log message; a getter fills exactly-sized heap buffers with initialized values;
 * a restored FMU state steps to the same outputs. Prints one summary line and exits 1 on any
 * violation, 2 on a usage or loading problem.
 */
#define _POSIX_C_SOURCE 200809L
#include "dl.h"
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "harness.h"

#define API(X)                                                                               \
    X(InstantiateCoSimulation) X(InstantiateModelExchange) X(FreeInstance)                   \
    X(SetDebugLogging) X(EnterConfigurationMode) X(ExitConfigurationMode)                    \
    X(EnterInitializationMode) X(ExitInitializationMode) X(EnterEventMode) X(Terminate)      \
    X(Reset) X(GetFloat64) X(SetFloat64) X(GetInt32) X(SetInt32) X(GetInt64) X(SetInt64)     \
    X(GetUInt64) X(SetUInt64) X(GetBoolean) X(SetBoolean) X(GetFloat32) X(GetString)         \
    X(GetFMUState) X(SetFMUState) X(FreeFMUState) X(SerializedFMUStateSize)                  \
    X(SerializeFMUState) X(DeserializeFMUState) X(DoStep) X(EnterStepMode)                   \
    X(GetDirectionalDerivative) X(GetOutputDerivatives) X(SetTime)
#define API_FIELD(name) fmi3##name##TYPE *name;
static struct { API(API_FIELD) } api;

typedef enum { H_INST, H_CONF, H_INIT, H_STEP, H_TERM, H_ERROR } HState;
static const char *const hstate_name[] = {"instantiated", "configuration", "initialization",
                                          "step", "terminated", "error"};

typedef struct {
    char type, causality;
    size_t size; /* 0: sized by the structural parameter */
} Var;

static const char *token;
static Var vars[512];
static size_t n_vars;
static fmi3ValueReference horizon_vr; /* 0: none */
static uint64_t horizon_start = 1, horizon_max = 1;
static unsigned long logs, inits, steps, restores;
static int random_phase_on; /* random bad arguments in the lifecycle calls too */

typedef struct {
    fmi3Instance c;
    HState state;
    double time;
    uint64_t horizon;
    unsigned long messages;
} Inst;


static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    Inst *in = (Inst *)env;
    logs++;
    EXPECT(in != NULL, "logger called without the instance environment");
    EXPECT((int)status >= 0 && (int)status <= 4, "log message with status %d", (int)status);
    EXPECT(category != NULL && message != NULL, "log message without category or text");
    if (message != NULL && strlen(message) == 0) VIOLATION("empty log message");
    if (in != NULL) in->messages++;
    if (getenv("FMI_ABUSE_VERBOSE") != NULL && message != NULL)
        fprintf(stderr, "  [%d %s] %s\n", (int)status, category, message);
}

/* The instance's message count just before the call POST makes (see fmi_abuse.c). */
static unsigned long logs_before;

static fmi3Status post(Inst *in, fmi3Status st, const char *what, int must_fail, int line) {
    const int logged = in == NULL || in->messages != logs_before;
    if (!check_status(line, what, (int)st, 4, must_fail, in != NULL ? hstate_name[in->state] : "-",
                      logged))
        return fmi3Fatal;
    return st;
}
#define POST(in, call, what, must_fail) \
    post((in), (logs_before = (in) != NULL ? (in)->messages : 0, (call)), (what), (must_fail), \
         __LINE__)


static size_t size_of(const Inst *in, fmi3ValueReference vr) {
    if (vr == 0) return 1;
    return vars[vr - 1].size > 0 ? vars[vr - 1].size : (size_t)in->horizon;
}

static char type_of(fmi3ValueReference vr) { return vr == 0 ? 'F' : vars[vr - 1].type; }

/* ------------------------------------------------------------------ lifecycle --- */

static int instantiate(Inst *in) {
    memset(in, 0, sizeof *in);
    in->c = api.InstantiateCoSimulation("abuse", token, NULL, fmi3False, rnd(2) == 0, fmi3False,
                                        fmi3False, NULL, 0, in, logger, NULL);
    calls++;
    if (in->c == NULL) {
        VIOLATION("fmi3InstantiateCoSimulation with valid arguments returned NULL");
        return 0;
    }
    in->state = H_INST;
    in->horizon = horizon_start;
    return 1;
}

static void lifecycle(Inst *in, int which) {
    fmi3Status st;
    const HState s = in->state;
    switch (which) {
    case 0:
        st = POST(in, api.EnterConfigurationMode(in->c), "EnterConfigurationMode", s != H_INST);
        if (st == fmi3OK && s == H_INST) in->state = H_CONF;
        break;
    case 1:
        st = POST(in, api.ExitConfigurationMode(in->c), "ExitConfigurationMode", s != H_CONF);
        if (st == fmi3OK && s == H_CONF) in->state = H_INST;
        break;
    case 2: {
        const double start = random_phase_on && rnd(20) == 0 ? NAN : 0.0;
        st = POST(in, api.EnterInitializationMode(in->c, fmi3False, 0.0, start, fmi3False, 0.0),
                  "EnterInitializationMode", s != H_INST || isnan(start));
        if (s == H_INST) in->state = st <= fmi3Warning ? H_INIT : H_ERROR;
        in->time = 0.0;
        break;
    }
    case 3:
        st = POST(in, api.ExitInitializationMode(in->c), "ExitInitializationMode", s != H_INIT);
        if (s == H_INIT) in->state = st <= fmi3Warning ? H_STEP : H_ERROR;
        if (s == H_INIT && st <= fmi3Warning) inits++;
        break;
    case 4:
        st = POST(in, api.Terminate(in->c), "Terminate", s != H_STEP);
        if (s == H_STEP && st <= fmi3Warning) in->state = H_TERM;
        break;
    default:
        st = POST(in, api.Reset(in->c), "Reset", 0);
        EXPECT(st <= fmi3Warning, "Reset failed in state %s", hstate_name[s]);
        in->state = H_INST;
        in->horizon = horizon_start;
        in->time = 0.0;
        break;
    }
}

static void do_step(Inst *in, int bad) {
    fmi3Boolean event = fmi3True, terminate = fmi3True, early = fmi3True;
    fmi3Float64 last = -1.0;
    const double t = bad == 1 ? in->time + 1.0 : in->time, h = bad == 2 ? -0.01 : 0.01;
    const HState s = in->state;
    fmi3Status st = POST(in, api.DoStep(in->c, t, h, fmi3False, &event, &terminate, &early, &last),
                         "DoStep", s != H_STEP || bad);
    if (s != H_STEP) return;
    if (st <= fmi3Warning) {
        steps++;
        in->time += h;
        EXPECT(!event && !terminate && !early, "DoStep asked for events or an early return");
        EXPECT(fabs(last - in->time) < 1e-9, "lastSuccessfulTime %g, not %g", last, in->time);
    } else {
        in->state = H_ERROR;
    }
}

/* ------------------------------------------------------------------ get and set --- */

static void random_get(Inst *in) {
    const fmi3ValueReference vr = (fmi3ValueReference)rnd((unsigned)n_vars + 2);
    const int known = vr <= n_vars, wrong_size = rnd(6) == 0;
    const size_t n = known ? size_of(in, vr) + (wrong_size ? 1 : 0) : 1;
    const char type = known ? type_of(vr) : 'F';
    const int must = !known || wrong_size || in->state == H_INST;
    void *values = xmalloc(n > 0 ? n * 8 : 8);
    size_t k;
    fmi3Status st;
    switch (type) {
    case 'F': st = POST(in, api.GetFloat64(in->c, &vr, 1, values, n), "GetFloat64", must); break;
    case 'I': st = POST(in, api.GetInt32(in->c, &vr, 1, values, n), "GetInt32", must); break;
    case 'E': st = POST(in, api.GetInt64(in->c, &vr, 1, values, n), "GetInt64", must); break;
    case 'U': st = POST(in, api.GetUInt64(in->c, &vr, 1, values, n), "GetUInt64", must); break;
    default: st = POST(in, api.GetBoolean(in->c, &vr, 1, values, n), "GetBoolean", must); break;
    }
    /* the wrong getter for the type is refused too */
    if (known && type != 'U')
        POST(in, api.GetUInt64(in->c, &vr, 1, values, n), "GetUInt64(wrong type)", 1);
    if (st <= fmi3Warning) {
        unsigned long odd = 0;
        for (k = 0; k < n; k++) { /* branch on every value: valgrind flags uninitialized ones */
            if (type == 'F') odd += !isfinite(((double *)values)[k]);
            else if (type == 'B') odd += ((fmi3Boolean *)values)[k] ? 1 : 0;
            else if (type == 'I') odd += ((fmi3Int32 *)values)[k] < 0;
            else odd += ((int64_t *)values)[k] < 0;
        }
        if (odd > n) fputc('?', stderr);
    } else if (!must && (in->state == H_INIT || in->state == H_STEP)) {
        in->state = H_ERROR; /* the outputs could not be computed: bad parameters */
    }
    free(values);
}

/* Must setting variable vr in state s fail (rule of the glue)? */
static int set_refused(const Inst *in, fmi3ValueReference vr) {
    const char c = vr == 0 ? 'x' : vars[vr - 1].causality;
    const HState s = in->state;
    if (vr == 0 || vr > n_vars || c == 'c' || c == 'o') return 1;
    if (s == H_TERM || s == H_ERROR) return 1;
    if (c == 's') return s != H_CONF;
    if (s == H_CONF) return 1;
    if (c == 'p') return s == H_STEP;
    return 0;
}

static void random_set(Inst *in) {
    const fmi3ValueReference vr = (fmi3ValueReference)rnd((unsigned)n_vars + 2);
    const int known = vr <= n_vars, wrong_size = rnd(6) == 0;
    const size_t right = known ? size_of(in, vr) : 1;
    const size_t n = !wrong_size ? right : rnd(2) == 0 ? right + 1 : right - 1;
    const char type = known ? type_of(vr) : 'F';
    const int must = !known || wrong_size || set_refused(in, vr);
    size_t k;
    fmi3Status st;
    if (type == 'F') {
        double *v = xmalloc((n) * sizeof *v);
        for (k = 0; k < n; k++)
            v[k] = rnd(30) == 0 ? NAN : rnd(30) == 0 ? INFINITY : uniform(-1.0, 1.0);
        st = POST(in, api.SetFloat64(in->c, &vr, 1, v, n), "SetFloat64", must);
        free(v);
    } else if (type == 'I' || type == 'E') {
        int64_t *v = xmalloc((n) * sizeof *v);
        for (k = 0; k < n; k++) v[k] = rnd(10) == 0 ? INT64_MIN : (int64_t)rnd(6);
        if (type == 'I')
            st = POST(in, api.SetInt32(in->c, &vr, 1, (fmi3Int32 *)v, n), "SetInt32", must);
        else st = POST(in, api.SetInt64(in->c, &vr, 1, v, n), "SetInt64", must);
        free(v);
    } else if (type == 'U') {
        uint64_t *v = xmalloc((n) * sizeof *v);
        for (k = 0; k < n; k++)
            v[k] = rnd(8) == 0 ? UINT64_MAX : rnd(8) == 0 ? 0 : 1 + rnd((unsigned)horizon_max);
        st = POST(in, api.SetUInt64(in->c, &vr, 1, v, n), "SetUInt64", must || v[0] == 0 ||
                  v[0] > horizon_max);
        if (st <= fmi3Warning && known && vars[vr - 1].causality == 's') in->horizon = v[0];
        free(v);
    } else {
        fmi3Boolean *v = xmalloc((n) * sizeof *v);
        for (k = 0; k < n; k++) v[k] = rnd(2) == 0;
        st = POST(in, api.SetBoolean(in->c, &vr, 1, v, n), "SetBoolean", must);
        free(v);
    }
    (void)st;
}

/* ------------------------------------------------------------------- FMU states --- */

/* Save, step, restore, step again: the same outputs; then serialize and restore from bytes. */
static void state_round_trip(Inst *in) {
    fmi3FMUState s = NULL, s2 = NULL;
    size_t size = 0, k, n_out = 0;
    int have_first;
    fmi3Byte *bytes;
    double *first, *second, t0;
    fmi3ValueReference out[512];
    for (k = 0; k < n_vars; k++)
        if (vars[k].type == 'F' && vars[k].causality == 'o' && vars[k].size == 1)
            out[n_out++] = (fmi3ValueReference)(k + 1);
    if (in->state != H_STEP) return;
    if (POST(in, api.GetFMUState(in->c, &s), "GetFMUState", 0) > fmi3Warning) return;
    t0 = in->time;
    first = xmalloc((n_out) * sizeof *first);
    second = xmalloc((n_out) * sizeof *second);
    do_step(in, 0);
    have_first = in->state == H_STEP &&
                 POST(in, api.GetFloat64(in->c, out, n_out, first, n_out), "GetFloat64(outputs)",
                      0) <= fmi3Warning;
    if (POST(in, api.SetFMUState(in->c, s), "SetFMUState", 0) <= fmi3Warning) {
        in->state = H_STEP;
        in->time = t0;
        restores++;
        do_step(in, 0);
        if (have_first && in->state == H_STEP &&
            POST(in, api.GetFloat64(in->c, out, n_out, second, n_out), "GetFloat64(outputs)",
                 0) <= fmi3Warning) {
            for (k = 0; k < n_out; k++)
                EXPECT(first[k] == second[k] || (isnan(first[k]) && isnan(second[k])),
                       "restored state steps output %u to %.17g, not %.17g", out[k], second[k],
                       first[k]);
        }
    }
    POST(in, api.SerializedFMUStateSize(in->c, s, &size), "SerializedFMUStateSize", 0);
    bytes = xmalloc(size + 8);
    POST(in, api.SerializeFMUState(in->c, s, bytes, size > 0 ? size - 1 : 0),
         "SerializeFMUState(short buffer)", 1);
    POST(in, api.SerializeFMUState(in->c, s, bytes, size), "SerializeFMUState", 0);
    POST(in, api.DeserializeFMUState(in->c, bytes, size / 2, &s2), "DeserializeFMUState(half)", 1);
    POST(in, api.DeserializeFMUState(in->c, bytes, size + 8, &s2), "DeserializeFMUState(long)", 1);
    bytes[0] ^= 0x5A;
    POST(in, api.DeserializeFMUState(in->c, bytes, size, &s2), "DeserializeFMUState(garbage)", 1);
    bytes[0] ^= 0x5A;
    if (POST(in, api.DeserializeFMUState(in->c, bytes, size, &s2), "DeserializeFMUState", 0) <=
        fmi3Warning) {
        if (POST(in, api.SetFMUState(in->c, s2), "SetFMUState(deserialized)", 0) <= fmi3Warning) {
            in->state = H_STEP;
            in->time = t0;
        }
    }
    POST(in, api.FreeFMUState(in->c, &s2), "FreeFMUState", 0);
    EXPECT(s2 == NULL, "FreeFMUState left the pointer set");
    POST(in, api.FreeFMUState(in->c, &s), "FreeFMUState", 0);
    POST(in, api.SetFMUState(in->c, NULL), "SetFMUState(NULL)", 1);
    free(bytes);
    free(first);
    free(second);
}

/* --------------------------------------------------------------- fixed sequence --- */

static void null_instance_calls(void) {
    fmi3ValueReference vr = 1;
    double r = 0.0;
    fmi3FMUState s = NULL;
    fmi3Boolean b = fmi3False;
    Inst *const none = NULL;
    POST(none, api.SetDebugLogging(NULL, fmi3True, 0, NULL), "SetDebugLogging(NULL)", 1);
    POST(none, api.EnterConfigurationMode(NULL), "EnterConfigurationMode(NULL)", 1);
    POST(none, api.EnterInitializationMode(NULL, fmi3False, 0, 0, fmi3False, 0),
         "EnterInitializationMode(NULL)", 1);
    POST(none, api.ExitInitializationMode(NULL), "ExitInitializationMode(NULL)", 1);
    POST(none, api.Terminate(NULL), "Terminate(NULL)", 1);
    POST(none, api.Reset(NULL), "Reset(NULL)", 1);
    POST(none, api.GetFloat64(NULL, &vr, 1, &r, 1), "GetFloat64(NULL)", 1);
    POST(none, api.SetFloat64(NULL, &vr, 1, &r, 1), "SetFloat64(NULL)", 1);
    POST(none, api.GetFMUState(NULL, &s), "GetFMUState(NULL)", 1);
    POST(none, api.DoStep(NULL, 0, 0.01, fmi3False, &b, &b, &b, &r), "DoStep(NULL)", 1);
    api.FreeInstance(NULL);
    calls++;
}

static void fixed_sequence(void) {
    Inst a;
    fmi3ValueReference vr = 1, bad = (fmi3ValueReference)(n_vars + 1);
    double r[2] = {0.0, 0.0};
    fmi3Boolean b = fmi3False;
    uint64_t h;
    null_instance_calls();
    memset(&a, 0, sizeof a);
    EXPECT(api.InstantiateCoSimulation("x", "{wrong}", NULL, fmi3False, fmi3False, fmi3False,
                                       fmi3False, NULL, 0, &a, logger, NULL) == NULL,
           "a wrong instantiationToken was accepted");
    EXPECT(a.messages > 0, "a refused instantiation logged nothing");
    EXPECT(api.InstantiateCoSimulation("x", token, NULL, fmi3False, fmi3False, fmi3True,
                                       fmi3False, NULL, 0, &a, logger, NULL) == NULL,
           "eventModeUsed was accepted without event mode");
    EXPECT(api.InstantiateModelExchange("x", token, NULL, fmi3False, fmi3False, &a, logger) ==
               NULL, "model exchange was accepted");
    calls += 3;
    if (!instantiate(&a)) exit(1);
    POST(&a, api.GetFloat64(a.c, &vr, 1, r, 1), "GetFloat64(instantiated)", 1);
    POST(&a, api.SetFloat64(a.c, &bad, 1, r, 1), "SetFloat64(unknown vr)", 1);
    POST(&a, api.SetFloat64(a.c, NULL, 1, r, 1), "SetFloat64(NULL vr)", 1);
    POST(&a, api.GetFloat32(a.c, &vr, 1, (float *)r, 1), "GetFloat32", 1);
    POST(&a, api.GetString(a.c, &vr, 1, (fmi3String *)r, 1), "GetString", 1);
    POST(&a, api.EnterEventMode(a.c), "EnterEventMode", 1);
    POST(&a, api.EnterStepMode(a.c), "EnterStepMode", 1);
    POST(&a, api.SetTime(a.c, 0.0), "SetTime", 1);
    POST(&a, api.GetDirectionalDerivative(a.c, &vr, 1, &vr, 1, r, 1, r, 1), "GetDD", 1);
    POST(&a, api.GetOutputDerivatives(a.c, &vr, 1, (fmi3Int32 *)&vr, r, 1), "GetOD", 1);
    if (horizon_vr > 0) {
        h = 1;
        POST(&a, api.SetUInt64(a.c, &horizon_vr, 1, &h, 1), "SetUInt64(horizon, instantiated)", 1);
        lifecycle(&a, 0);
        for (h = 0; h <= horizon_max + 1; h += horizon_max + 1)
            POST(&a, api.SetUInt64(a.c, &horizon_vr, 1, &h, 1), "SetUInt64(horizon, range)", 1);
        h = UINT64_MAX;
        POST(&a, api.SetUInt64(a.c, &horizon_vr, 1, &h, 1), "SetUInt64(horizon, huge)", 1);
        h = horizon_max > 1 ? horizon_max - 1 : 1;
        if (POST(&a, api.SetUInt64(a.c, &horizon_vr, 1, &h, 1), "SetUInt64(horizon)", 0) <=
            fmi3Warning)
            a.horizon = h;
        POST(&a, api.GetUInt64(a.c, &horizon_vr, 1, &h, 1), "GetUInt64(horizon)", 0);
        EXPECT(h == a.horizon, "horizon reads back %llu, not %llu", (unsigned long long)h,
               (unsigned long long)a.horizon);
        lifecycle(&a, 1);
    }
    lifecycle(&a, 2);
    lifecycle(&a, 3);
    EXPECT(a.state == H_STEP, "initialization with the start values failed");
    POST(&a, api.DoStep(a.c, a.time, 0.01, fmi3False, NULL, &b, &b, r), "DoStep(NULL out)", 1);
    do_step(&a, 0);
    do_step(&a, 0);
    state_round_trip(&a);
    do_step(&a, 1);
    EXPECT(a.state == H_ERROR, "a wrong communication point did not end in the error state");
    lifecycle(&a, 5);
    api.FreeInstance(a.c);
    calls++;
}

/* --------------------------------------------------------------------- random --- */

static void random_phase(unsigned long ops) {
    Inst in;
    unsigned long op;
    random_phase_on = 1;
    if (!instantiate(&in)) exit(1);
    for (op = 0; op < ops; op++) {
        op_index = op + 1;
        const unsigned pick = rnd(100);
        if (pick < 30) random_set(&in);
        else if (pick < 55) random_get(&in);
        else if (pick < 80) do_step(&in, rnd(15) == 0 ? 1 + (int)rnd(2) : 0);
        else if (pick < 96) lifecycle(&in, (int)rnd(6));
        else if (pick < 98) state_round_trip(&in);
        else {
            api.FreeInstance(in.c);
            calls++;
            if (!instantiate(&in)) exit(1);
        }
        if (in.state == H_INST && rnd(4) == 0) { /* get back to stepping often */
            lifecycle(&in, 2);
            lifecycle(&in, 3);
        }
    }
    api.FreeInstance(in.c);
    calls++;
}

static void parse_variables(const char *spec) {
    const char *p = spec;
    while (*p != '\0' && n_vars < sizeof vars / sizeof vars[0]) {
        Var *v = &vars[n_vars++];
        v->type = p[0];
        v->causality = p[1];
        p += 2;
        if (*p == 'h') {
            v->size = 0;
            p++;
        } else {
            v->size = (size_t)strtoul(p, (char **)&p, 10);
        }
        if (v->causality == 's') {
            horizon_vr = (fmi3ValueReference)n_vars;
            horizon_start = horizon_max = v->size;
            v->size = 1;
        }
        if (*p == ',') p++;
    }
}

int main(int argc, char **argv) {
    void *lib;
    if (argc != 6) {
        fprintf(stderr, "usage: %s BINARY TOKEN SEED OPS VARIABLES\n", argv[0]);
        return 2;
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "cannot load %s: %s\n", argv[1], dlerror());
        return 2;
    }
#define API_LOAD(name)                                                      \
    *(void **)(&api.name) = dlsym(lib, "fmi3" #name);                       \
    if (api.name == NULL) {                                                 \
        fprintf(stderr, "%s does not export fmi3" #name "\n", argv[1]);     \
        return 2;                                                           \
    }
    API(API_LOAD)
    token = argv[2];
    seed_rng(argv[3]);
    parse_variables(argv[5]);
    fixed_sequence();
    random_phase(strtoul(argv[4], NULL, 10));
    printf("fmi3_abuse: calls=%lu must_fail=%lu inits=%lu steps=%lu restores=%lu logs=%lu "
           "violations=%lu\n", calls, must_fail_checks, inits, steps, restores, logs, violations);
    dlclose(lib);
    return violations > 0 ? 1 : 0;
}
