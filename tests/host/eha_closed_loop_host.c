/*
 * eha_closed_loop_host: a minimal FMI 2.0 Co-Simulation master in C, the kind of host a
 * Windows tool is, for the packaged EhaController and EhaArmPlant binaries.
 *
 * It loads the two shared libraries (LoadLibrary on Windows, dlopen elsewhere), instantiates
 * both with their default parameters, and runs the closed loop of the paper's demand case 1
 * with the project's sampling convention (README "Sampling convention"): at each communication
 * point t_k, plant outputs at t_k and the demand at t_k -> controller, controller doStep(t_k, h),
 * u -> plant (with the demand), plant doStep(t_k, h). One CSV row per communication point,
 * every value printed with 17 significant digits (round-trip exact):
 *     t,y1,y2,u1,u2,e1,e2
 *
 * Built by tests/python/test_win64.py twice from this one file: with mingw-w64 for Windows
 * (run under wine, on the win64 DLLs) and with the host's cc for Linux (on the linux64 .so
 * files), so the two runs differ only in the binaries under test.
 *
 * usage: eha_closed_loop_host CONTROLLER_LIB CONTROLLER_GUID CONTROLLER_RESOURCES_URI
 *            PLANT_LIB PLANT_GUID PLANT_RESOURCES_URI STOP_TIME STEP
 *            CONTROLLER_INPUT_VRS CONTROLLER_OUTPUT_VRS PLANT_INPUT_VRS PLANT_OUTPUT_VRS
 * The value-reference lists are comma-separated, in the order of the arrays below (the test
 * reads them from the modelDescriptions by name).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_t;
static library_t open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library_t lib, const char *name) { return (void *)GetProcAddress(lib, name); }
#else
#include <dlfcn.h>
typedef void *library_t;
static library_t open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_t lib, const char *name) { return dlsym(lib, name); }
#endif

/* fmi2TypesPlatform.h / fmi2FunctionTypes.h, the parts used here. */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                      fmi2Boolean, fmi2Real);
typedef fmi2Status (*OneArg)(fmi2Component);
typedef fmi2Status (*RealIo)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetRealFn)(fmi2Component, const fmi2ValueReference *, size_t,
                                const fmi2Real *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);

typedef struct {
    library_t lib;
    fmi2Component c;
    const char *name;
    OneArg enter_init, exit_init, terminate;
    RealIo get_real;
    SetRealFn set_real;
    DoStep do_step;
    FreeInstance free_instance;
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    /* The FMUs pass preformatted messages with '%' escaped as "%%" (printf-like contract). */
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s] %s (status %d): ", instance, category, (int)status);
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static void die(const char *what, const char *detail) {
    fprintf(stderr, "eha_closed_loop_host: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(1);
}

static void *need(library_t lib, const char *name) {
    void *f = symbol(lib, name);
    if (!f) die("missing symbol", name);
    return f;
}

static void check(fmi2Status s, const Fmu *f, const char *call) {
    if (s != fmi2OK && s != fmi2Warning) {
        fprintf(stderr, "eha_closed_loop_host: %s: %s returned %d\n", f->name, call, (int)s);
        exit(1);
    }
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static Fmu load(const char *path, const char *name, const char *guid, const char *resources) {
    Fmu f;
    memset(&f, 0, sizeof f);
    f.name = name;
    f.lib = open_library(path);
    if (!f.lib) die("cannot load", path);
    Instantiate instantiate = (Instantiate)need(f.lib, "fmi2Instantiate");
    SetupExperiment setup = (SetupExperiment)need(f.lib, "fmi2SetupExperiment");
    f.enter_init = (OneArg)need(f.lib, "fmi2EnterInitializationMode");
    f.exit_init = (OneArg)need(f.lib, "fmi2ExitInitializationMode");
    f.terminate = (OneArg)need(f.lib, "fmi2Terminate");
    f.get_real = (RealIo)need(f.lib, "fmi2GetReal");
    f.set_real = (SetRealFn)need(f.lib, "fmi2SetReal");
    f.do_step = (DoStep)need(f.lib, "fmi2DoStep");
    f.free_instance = (FreeInstance)need(f.lib, "fmi2FreeInstance");
    f.c = instantiate(name, fmi2CoSimulation, guid, resources, &callbacks, 0, 0);
    if (!f.c) die("fmi2Instantiate failed", name);
    check(setup(f.c, 0, 0.0, 0.0, 0, 0.0), &f, "fmi2SetupExperiment");
    return f;
}

/* Parses exactly n comma-separated value references. */
static void parse_vrs(const char *list, fmi2ValueReference *vr, size_t n, const char *what) {
    const char *p = list;
    for (size_t i = 0; i < n; i++) {
        char *end;
        unsigned long v = strtoul(p, &end, 10);
        if (end == p || (i + 1 < n && *end != ',') || (i + 1 == n && *end != '\0'))
            die("bad value-reference list", what);
        vr[i] = (fmi2ValueReference)v;
        p = end + 1;
    }
}

/* Controller inputs: the measurements in the order of eha_validation.cosim.MEASURED
 * (y1 y2 v1 v2 pL1 pL2 xv1 xv2; the test passes their value references in that order), then the
 * demand (eha_validation.cosim.DEMAND). */
enum { Y1 = 0, Y2 = 1 };
enum { N_MEASURED = 8, N_DEMAND = 6, N_CTL_IN = N_MEASURED + N_DEMAND };
/* Controller outputs: u1 u2 e1 e2. Plant inputs: the demand, then u1 u2. */
enum { N_CTL_OUT = 4, N_PLANT_IN = N_DEMAND + 2 };

/* The paper's demand case 1 (Lmax = 0.058 m): y1d = Lmax/2 sin(pi/2 t), y2d = Lmax/2 sin(pi t).
 * Order: y1_ref y2_ref y1_ref_der y2_ref_der y1_ref_der2 y2_ref_der2. */
static void demand_case1(double t, double d[N_DEMAND]) {
    const double a = 0.5 * 0.058, pi = 3.14159265358979323846;
    const double w[2] = {0.5 * pi, pi};
    for (int i = 0; i < 2; i++) {
        d[i] = a * sin(w[i] * t);
        d[2 + i] = a * w[i] * cos(w[i] * t);
        d[4 + i] = -a * w[i] * w[i] * sin(w[i] * t);
    }
}

int main(int argc, char **argv) {
    if (argc != 13) {
        fprintf(stderr, "usage: %s CONTROLLER_LIB CONTROLLER_GUID CONTROLLER_RESOURCES_URI "
                        "PLANT_LIB PLANT_GUID PLANT_RESOURCES_URI STOP_TIME STEP "
                        "CONTROLLER_INPUT_VRS CONTROLLER_OUTPUT_VRS PLANT_INPUT_VRS "
                        "PLANT_OUTPUT_VRS\n",
                argv[0]);
        return 2;
    }
    const double stop = atof(argv[7]), h = atof(argv[8]);
    fmi2ValueReference ctl_in[N_CTL_IN], ctl_out[N_CTL_OUT], plant_in[N_PLANT_IN],
        plant_out[N_MEASURED];
    parse_vrs(argv[9], ctl_in, N_CTL_IN, "controller inputs");
    parse_vrs(argv[10], ctl_out, N_CTL_OUT, "controller outputs");
    parse_vrs(argv[11], plant_in, N_PLANT_IN, "plant inputs");
    parse_vrs(argv[12], plant_out, N_MEASURED, "plant outputs");
    if (!(h > 0.0) || !(stop > 0.0)) die("STOP_TIME and STEP must be positive", NULL);

    Fmu ctl = load(argv[1], "controller", argv[2], argv[3]);
    Fmu plant = load(argv[4], "plant", argv[5], argv[6]);
    Fmu *both[2] = {&ctl, &plant};
    for (int i = 0; i < 2; i++) {
        check(both[i]->enter_init(both[i]->c), both[i], "fmi2EnterInitializationMode");
        check(both[i]->exit_init(both[i]->c), both[i], "fmi2ExitInitializationMode");
    }

    double cin[N_CTL_IN], cout[N_CTL_OUT], pin[N_PLANT_IN];
    const long n = lround(stop / h);
    printf("t,y1,y2,u1,u2,e1,e2\n");
    for (long k = 0; k <= n; k++) {
        const double t = (double)k * h;
        check(plant.get_real(plant.c, plant_out, N_MEASURED, cin), &plant, "fmi2GetReal");
        demand_case1(t, cin + N_MEASURED);
        if (k == n) {
            printf("%.17g,%.17g,%.17g,,,,\n", t, cin[Y1], cin[Y2]);
            break;
        }
        check(ctl.set_real(ctl.c, ctl_in, N_CTL_IN, cin), &ctl, "fmi2SetReal");
        check(ctl.do_step(ctl.c, t, h, 1), &ctl, "fmi2DoStep");
        check(ctl.get_real(ctl.c, ctl_out, N_CTL_OUT, cout), &ctl, "fmi2GetReal");
        memcpy(pin, cin + N_MEASURED, sizeof(double) * N_DEMAND);
        pin[N_DEMAND] = cout[0];
        pin[N_DEMAND + 1] = cout[1];
        check(plant.set_real(plant.c, plant_in, N_PLANT_IN, pin), &plant, "fmi2SetReal");
        check(plant.do_step(plant.c, t, h, 1), &plant, "fmi2DoStep");
        printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, cin[Y1], cin[Y2], cout[0], cout[1],
               cout[2], cout[3]);
    }
    for (int i = 0; i < 2; i++) {
        check(both[i]->terminate(both[i]->c), both[i], "fmi2Terminate");
        both[i]->free_instance(both[i]->c);
    }
    return 0;
}
