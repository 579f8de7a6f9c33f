/* A minimal FMI 2.0 Co-Simulation master for benches/fmi_abi.rs: it dlopens two FMU binaries
 * (FlexArm and the closed-form baseline), drives both with the same calls - per communication
 * step fmi2SetReal(tau), fmi2DoStep(h = 1 ms), fmi2GetReal(q, dq, qm, dqm) - and prints the
 * median cost of that sequence for each, timed in interleaved batches so that a shared
 * machine's load hits both alike, and the largest difference of their states after 1 s.
 *
 * usage: harness <so> <guid> <vr: 3 dq_start, 3 tau, 12 outputs> <so> <guid> <vrs> */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <time.h>

typedef void *Component;
typedef struct { void *logger, *allocate, *release, *step_finished, *environment; } Callbacks;
typedef Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef int (*Setup)(Component, int, double, double, int, double);
typedef int (*Mode)(Component);
typedef int (*Reals)(Component, const unsigned *, size_t, double *);
typedef int (*DoStep)(Component, double, double, int);
typedef void (*Free)(Component);

static void logger(void *env, const char *name, int status, const char *category, const char *message, ...) {
    (void)env; (void)category;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s status %d] ", name, status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

typedef struct {
    Instantiate instantiate; Setup setup; Mode enter, exit, terminate; Reals set, get; DoStep step; Free release;
    unsigned dq_start[3], tau[3], out[12];
    const char *guid, *path;
    Component c;
    double t;
} Fmu;

static void *symbol(void *lib, const char *name) {
    void *s = dlsym(lib, name);
    if (!s) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return s;
}

static void load(Fmu *f, const char *path, const char *guid, char **vrs) {
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen %s: %s\n", path, dlerror()); exit(2); }
    f->path = path; f->guid = guid;
    f->instantiate = (Instantiate)symbol(lib, "fmi2Instantiate");
    f->setup = (Setup)symbol(lib, "fmi2SetupExperiment");
    f->enter = (Mode)symbol(lib, "fmi2EnterInitializationMode");
    f->exit = (Mode)symbol(lib, "fmi2ExitInitializationMode");
    f->terminate = (Mode)symbol(lib, "fmi2Terminate");
    f->set = (Reals)symbol(lib, "fmi2SetReal");
    f->get = (Reals)symbol(lib, "fmi2GetReal");
    f->step = (DoStep)symbol(lib, "fmi2DoStep");
    f->release = (Free)symbol(lib, "fmi2FreeInstance");
    for (int i = 0; i < 3; i++) f->dq_start[i] = atoi(vrs[i]);
    for (int i = 0; i < 3; i++) f->tau[i] = atoi(vrs[3 + i]);
    for (int i = 0; i < 12; i++) f->out[i] = atoi(vrs[6 + i]);
}

static const double TAU[3] = {2.0, -1.0, 0.5}, RATES[3] = {0.3, -0.4, 0.5}, H = 1e-3;

static void start(Fmu *f) {
    static Callbacks callbacks = {(void *)logger, (void *)calloc, (void *)free, NULL, NULL};
    if (f->c) f->release(f->c);
    f->c = f->instantiate("bench", 1, f->guid, "file:///tmp", &callbacks, 0, 0);
    if (!f->c) { fprintf(stderr, "%s: fmi2Instantiate failed\n", f->path); exit(2); }
    int status = f->setup(f->c, 0, 0.0, 0.0, 0, 0.0) | f->enter(f->c);
    status |= f->set(f->c, f->dq_start, 3, (double *)RATES) | f->set(f->c, f->tau, 3, (double *)TAU);
    status |= f->exit(f->c);
    if (status) { fprintf(stderr, "%s: initialization failed\n", f->path); exit(2); }
    f->t = 0.0;
}

static double sink;

static void communication_step(Fmu *f) {
    double out[12];
    f->set(f->c, f->tau, 3, (double *)TAU);
    if (f->step(f->c, f->t, H, 1)) { fprintf(stderr, "%s: doStep failed at t = %g\n", f->path, f->t); exit(2); }
    f->get(f->c, f->out, 12, out);
    sink += out[0];
    f->t += H;
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int compare(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc != 1 + 2 * 20) { fprintf(stderr, "usage: harness (<so> <guid> <18 value references>) x 2\n"); return 2; }
    Fmu fmus[2] = {0};
    load(&fmus[0], argv[1], argv[2], argv + 3);
    load(&fmus[1], argv[21], argv[22], argv + 23);

    /* Agreement: both after 1 s from the same state under the same torques. */
    double state[2][12];
    for (int k = 0; k < 2; k++) {
        start(&fmus[k]);
        for (int s = 0; s < 1000; s++) communication_step(&fmus[k]);
        fmus[k].get(fmus[k].c, fmus[k].out, 12, state[k]);
    }
    double difference = 0;
    for (int i = 0; i < 12; i++) difference = fmax(difference, fabs(state[0][i] - state[1][i]));

    enum { BATCHES = 301, PER_BATCH = 200 };
    static double samples[2][BATCHES];
    for (int k = 0; k < 2; k++) start(&fmus[k]);
    for (int b = 0; b < BATCHES; b++) {
        for (int k = 0; k < 2; k++) {
            /* Restart now and then: the arm stays near the state. */
            if (fmus[k].t > 0.99) start(&fmus[k]);
            double t0 = now();
            for (int s = 0; s < PER_BATCH; s++) communication_step(&fmus[k]);
            samples[k][b] = (now() - t0) / PER_BATCH * 1e9;
        }
    }
    for (int k = 0; k < 2; k++) qsort(samples[k], BATCHES, sizeof(double), compare);
    printf("%.1f %.1f %.3e %g\n", samples[0][BATCHES / 2], samples[1][BATCHES / 2], difference, sink * 0);
    for (int k = 0; k < 2; k++) { fmus[k].terminate(fmus[k].c); fmus[k].release(fmus[k].c); }
    return 0;
}
