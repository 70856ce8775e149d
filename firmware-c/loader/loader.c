/* A loader that checks a generated module's contract before it calls it (docs/controller.md,
 * "The contract"): the way a host program, a ctypes script or a bootloader should load a
 * controller it did not compile itself.
 *
 *     loader LIB NAME TYPE SHA256 PERIOD_NS
 *
 * LIB is the module built as a shared library, NAME its module name, TYPE the number type
 * the caller will pass (float, double or int32), SHA256 the spec hash the caller's gains
 * file records and PERIOD_NS the period the caller will run it at (0: continuous time).
 * The loader reads the contract's symbols, which have fixed C types, compares each with
 * what the caller assumed, and only then calls NAME_control once at the module's own
 * reference start, printing the command in m/s. Exit codes: 0 the contract matched and the
 * module ran, 2 bad usage or a missing symbol, 3 the contract differs from the assumption
 * (nothing is called), 4 the module returned a fault.
 */
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The contract version this loader understands. */
#define LOADER_ABI_VERSION 1u

static void *library;
static char symbol_name[256];

/* The address of NAME_suffix, or exit 2. */
static void *symbol(const char *name, const char *suffix)
{
    void *p;
    snprintf(symbol_name, sizeof symbol_name, "%s_%s", name, suffix);
    p = dlsym(library, symbol_name);
    if (p == NULL) {
        fprintf(stderr, "loader: the module has no symbol %s: not an arcsynth module of this contract\n",
            symbol_name);
        exit(2);
    }
    return p;
}

static uint32_t u32(const char *name, const char *suffix)
{
    return *(const uint32_t *)symbol(name, suffix);
}

static int mismatch(const char *what, const char *found, const char *assumed)
{
    fprintf(stderr, "loader: contract mismatch: %s is %s, the caller assumed %s; not calling the module\n",
        what, found, assumed);
    return 3;
}

/* The size of the caller's number type, or 0 for an unknown name. */
static uint32_t size_of(const char *type)
{
    if (strcmp(type, "float") == 0) {
        return (uint32_t)sizeof(float);
    }
    if (strcmp(type, "double") == 0) {
        return (uint32_t)sizeof(double);
    }
    if (strcmp(type, "int32") == 0) {
        return (uint32_t)sizeof(int32_t);
    }
    return 0;
}

/* Writes v (m or m/s, in units of `unit`) as the caller's type into out[k]. */
static void put(const char *type, void *out, size_t k, double v, double unit)
{
    if (strcmp(type, "float") == 0) {
        ((float *)out)[k] = (float)(v / unit);
    } else if (strcmp(type, "double") == 0) {
        ((double *)out)[k] = v / unit;
    } else {
        ((int32_t *)out)[k] = (int32_t)(v / unit + (v >= 0.0 ? 0.5 : -0.5));
    }
}

static double get(const char *type, const void *in, size_t k, double unit)
{
    if (strcmp(type, "float") == 0) {
        return (double)((const float *)in)[k] * unit;
    }
    if (strcmp(type, "double") == 0) {
        return ((const double *)in)[k] * unit;
    }
    return (double)((const int32_t *)in)[k] * unit;
}

typedef int (*control_p)(const void *eta, const void *eta_r, void *u);
typedef int (*control_pi)(void *state, const void *eta, const void *eta_r, void *u);
typedef void (*state_init)(void *state);

/* Calls the module once at its reference start; 0, or 4 on a fault. */
static int run(const char *name, const char *type)
{
    /* Room for three numbers of any of the types. */
    double eta[3], u[3];
    const double *start = (const double *)symbol(name, "reference_initial");
    double position = *(const double *)symbol(name, "position_unit");
    double speed = *(const double *)symbol(name, "speed_unit");
    uint32_t state_size = u32(name, "state_size");
    size_t k;
    int code;
    for (k = 0; k < 3; k++) {
        put(type, eta, k, start[k], position);
    }
    if (state_size == 0u) {
        control_p control = (control_p)(uintptr_t)symbol(name, "control");
        code = control(eta, eta, u);
    } else {
        /* The state the caller owns: as many bytes as the module says, aligned for any type. */
        void *state = calloc(1, state_size);
        if (state == NULL) {
            return 2;
        }
        ((state_init)(uintptr_t)symbol(name, "state_init"))(state);
        code = ((control_pi)(uintptr_t)symbol(name, "control"))(state, eta, eta, u);
        free(state);
    }
    if (code != 0) {
        fprintf(stderr, "loader: %s_control returned fault %d\n", name, code);
        return 4;
    }
    printf("u = %.9e %.9e %.9e m/s\n", get(type, u, 0, speed), get(type, u, 1, speed),
        get(type, u, 2, speed));
    return 0;
}

int main(int argc, char **argv)
{
    const char *name, *type, *sha;
    char found[32], assumed[32];
    uint32_t size, states;
    uint64_t period, want_period;
    if (argc != 6 || size_of(argv[3]) == 0) {
        fprintf(stderr, "usage: loader LIB NAME float|double|int32 SHA256 PERIOD_NS\n");
        return 2;
    }
    name = argv[2];
    type = argv[3];
    sha = argv[4];
    want_period = strtoull(argv[5], NULL, 10);
    library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) {
        fprintf(stderr, "loader: cannot load %s: %s\n", argv[1], dlerror());
        return 2;
    }
    if (u32(name, "abi_version") != LOADER_ABI_VERSION) {
        snprintf(found, sizeof found, "%u", (unsigned)u32(name, "abi_version"));
        snprintf(assumed, sizeof assumed, "%u", (unsigned)LOADER_ABI_VERSION);
        return mismatch("the contract version", found, assumed);
    }
    size = u32(name, "real_size");
    if (size != size_of(type)) {
        snprintf(found, sizeof found, "%u bytes", (unsigned)size);
        snprintf(assumed, sizeof assumed, "%s (%u bytes)", type, (unsigned)size_of(type));
        return mismatch("the number type's size", found, assumed);
    }
    states = u32(name, "states");
    if (u32(name, "tendons") != 3u || (states != 3u && states != 6u)) {
        return mismatch("the layout", "not 3 tendons with 3 or 6 states", "3 tendons");
    }
    period = *(const uint64_t *)symbol(name, "period_ns");
    if (period != want_period) {
        snprintf(found, sizeof found, "%llu ns", (unsigned long long)period);
        snprintf(assumed, sizeof assumed, "%llu ns", (unsigned long long)want_period);
        return mismatch("the certified period", found, assumed);
    }
    if (strcmp((const char *)symbol(name, "spec_sha256"), sha) != 0) {
        return mismatch("the spec's SHA-256", (const char *)symbol(name, "spec_sha256"), sha);
    }
    printf("contract: version %u, %u-byte numbers, %u states, period %llu ns, spec %s\n",
        (unsigned)LOADER_ABI_VERSION, (unsigned)size, (unsigned)states, (unsigned long long)period,
        sha);
    return run(name, type);
}
