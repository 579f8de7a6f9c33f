/* The baseline of benches/fmi_abi.rs: the thesis arm (3 links of 1 m, 10 kg point masses at the
 * distal ends, horizontal, every joint elastic with K = 100 N m/rad and rotor inertia 1 kg m^2)
 * written out by hand in closed form, integrated by an adaptive Dormand-Prince 5(4) with the
 * same tolerances and step cap as FlexArm (rtol 1e-10, atol 1e-12, max step 1 ms, step size
 * remembered across doSteps, FSAL inside a doStep), behind the FMI 2.0 calls a master makes.
 *
 * The dynamics are derived independently of FlexArm's articulated-body kernel: Lagrange's
 * equations in the absolute link angles theta_j = q_1 + ... + q_j, where for point masses at the
 * link ends M_jk = mu_jk l_j l_k cos(theta_j - theta_k) with mu_jk = sum_{i >= max(j,k)} m_i, and
 * the velocity terms are h_j = sum_k mu_jk l_j l_k sin(theta_j - theta_k) w_k^2; the generalised
 * force on theta_j is tau_link_j - tau_link_{j+1}. The 3x3 system is solved by Cramer's rule.
 *
 * Value references: 0-2 dq_start, 3-5 tau, 6-17 q, dq, qm, dqm (3 each), 18 solver.rtol. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef int fmi2Status; /* 0 OK, 3 error */

enum { N = 3, DIM = 12 };
static const double LENGTH = 1.0, MASS = 10.0, STIFFNESS = 100.0, ROTOR = 1.0;

typedef struct {
    double y[DIM]; /* q, dq, qm, dqm */
    double tau[N];
    double rtol, atol, max_step, next_step, previous_error;
} Arm;

static void derivative(const Arm *arm, const double *y, double *f) {
    const double *q = y, *dq = y + 3, *qm = y + 6, *dqm = y + 9;
    double theta[N], w[N], spring[N];
    theta[0] = q[0]; theta[1] = q[0] + q[1]; theta[2] = theta[1] + q[2];
    w[0] = dq[0]; w[1] = dq[0] + dq[1]; w[2] = w[1] + dq[2];
    for (int i = 0; i < N; i++) spring[i] = STIFFNESS * (qm[i] - q[i]);
    const double mu[N] = {3 * MASS, 2 * MASS, MASS}; /* mu_jk = mu[max(j,k)] */
    double c01 = cos(theta[0] - theta[1]), s01 = sin(theta[0] - theta[1]);
    double c02 = cos(theta[0] - theta[2]), s02 = sin(theta[0] - theta[2]);
    double c12 = cos(theta[1] - theta[2]), s12 = sin(theta[1] - theta[2]);
    double l2 = LENGTH * LENGTH;
    double a = mu[0] * l2, b = mu[1] * l2 * c01, c = mu[2] * l2 * c02;
    double d = mu[1] * l2, e = mu[2] * l2 * c12, g = mu[2] * l2;
    /* M = [[a, b, c], [b, d, e], [c, e, g]] */
    double r0 = spring[0] - spring[1] - (mu[1] * l2 * s01 * w[1] * w[1] + mu[2] * l2 * s02 * w[2] * w[2]);
    double r1 = spring[1] - spring[2] - (-mu[1] * l2 * s01 * w[0] * w[0] + mu[2] * l2 * s12 * w[2] * w[2]);
    double r2 = spring[2] - (-mu[2] * l2 * s02 * w[0] * w[0] - mu[2] * l2 * s12 * w[1] * w[1]);
    double m00 = d * g - e * e, m01 = c * e - b * g, m02 = b * e - c * d;
    double m11 = a * g - c * c, m12 = b * c - a * e, m22 = a * d - b * b;
    double inv = 1.0 / (a * m00 + b * m01 + c * m02);
    double alpha0 = (m00 * r0 + m01 * r1 + m02 * r2) * inv;
    double alpha1 = (m01 * r0 + m11 * r1 + m12 * r2) * inv;
    double alpha2 = (m02 * r0 + m12 * r1 + m22 * r2) * inv;
    for (int i = 0; i < N; i++) {
        f[i] = dq[i];
        f[6 + i] = dqm[i];
        f[9 + i] = (arm->tau[i] - spring[i]) / ROTOR;
    }
    f[3] = alpha0; f[4] = alpha1 - alpha0; f[5] = alpha2 - alpha1;
}

/* Dormand-Prince 5(4), Hairer-Wanner's coefficients and PI step control. */
static int integrate(Arm *arm, double t, double end) {
    static const double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
    static const double a21 = 1.0 / 5, a31 = 3.0 / 40, a32 = 9.0 / 40, a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    static const double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
    static const double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176, a65 = -5103.0 / 18656;
    static const double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
    static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
    const double beta = 0.04, alpha = 0.2 - 0.75 * beta;
    double k1[DIM], k2[DIM], k3[DIM], k4[DIM], k5[DIM], k6[DIM], k7[DIM], s[DIM], yn[DIM];
    double *y = arm->y;
    (void)c2; (void)c3; (void)c4; (void)c5; /* autonomous system */
    derivative(arm, y, k1);
    double h = arm->next_step > 0 ? arm->next_step : 1e-4;
    int just_rejected = 0;
    for (int attempts = 0; attempts < 100000; attempts++) {
        double planned = h < arm->max_step ? h : arm->max_step;
        int last = planned * 1.01 >= end - t;
        double step = last ? end - t : planned;
        for (int i = 0; i < DIM; i++) s[i] = y[i] + step * a21 * k1[i];
        derivative(arm, s, k2);
        for (int i = 0; i < DIM; i++) s[i] = y[i] + step * (a31 * k1[i] + a32 * k2[i]);
        derivative(arm, s, k3);
        for (int i = 0; i < DIM; i++) s[i] = y[i] + step * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
        derivative(arm, s, k4);
        for (int i = 0; i < DIM; i++) s[i] = y[i] + step * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
        derivative(arm, s, k5);
        for (int i = 0; i < DIM; i++) s[i] = y[i] + step * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
        derivative(arm, s, k6);
        for (int i = 0; i < DIM; i++) yn[i] = y[i] + step * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
        derivative(arm, yn, k7);
        double sum = 0;
        for (int i = 0; i < DIM; i++) {
            double err = step * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
            double scale = arm->atol + arm->rtol * fmax(fabs(y[i]), fabs(yn[i]));
            sum += (err / scale) * (err / scale);
        }
        double error = sqrt(sum / DIM);
        if (!(error == error)) return 3;
        if (error <= 1.0) {
            double factor = pow(error, alpha) / pow(arm->previous_error, beta) / 0.9;
            factor = fmin(fmax(factor, 0.1), 5.0);
            double proposal = step / factor;
            if (just_rejected && proposal > step) proposal = step;
            arm->previous_error = fmax(error, 1e-4);
            arm->next_step = step < planned ? fmax(proposal, planned) : proposal;
            memcpy(y, yn, sizeof yn);
            memcpy(k1, k7, sizeof k7);
            if (last) return 0;
            t += step;
            h = proposal;
            just_rejected = 0;
        } else {
            h = step / fmin(pow(error, alpha) / 0.9, 5.0);
            just_rejected = 1;
        }
    }
    return 3;
}

typedef struct { void *logger, *allocate, *release, *step_finished, *environment; } Callbacks;

fmi2Component fmi2Instantiate(const char *name, int type, const char *guid, const char *resources, const Callbacks *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    (void)name; (void)type; (void)guid; (void)resources; (void)callbacks; (void)visible; (void)logging;
    Arm *arm = calloc(1, sizeof(Arm));
    if (!arm) return NULL;
    const double start[N] = {60 * M_PI / 180, -120 * M_PI / 180, 60 * M_PI / 180};
    for (int i = 0; i < N; i++) arm->y[i] = arm->y[6 + i] = start[i];
    arm->rtol = 1e-10; arm->atol = 1e-12; arm->max_step = 1e-3; arm->previous_error = 1e-4;
    return arm;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, double tol, double start, fmi2Boolean stop_defined, double stop) {
    (void)c; (void)tol_defined; (void)tol; (void)start; (void)stop_defined; (void)stop;
    return 0;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Arm *arm = c;
    for (int i = 0; i < N; i++) arm->y[9 + i] = arm->y[3 + i]; /* motors start with the links' rates */
    return 0;
}
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return 0; }
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const fmi2Real *value) {
    Arm *arm = c;
    for (size_t k = 0; k < n; k++) {
        unsigned r = vr[k];
        if (r < 3) arm->y[3 + r] = value[k];
        else if (r < 6) arm->tau[r - 3] = value[k];
        else if (r == 18) arm->rtol = value[k];
        else return 3;
    }
    return 0;
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, fmi2Real *value) {
    Arm *arm = c;
    for (size_t k = 0; k < n; k++) {
        unsigned r = vr[k];
        if (r >= 6 && r < 18) value[k] = arm->y[r - 6];
        else if (r == 18) value[k] = arm->rtol;
        else return 3;
    }
    return 0;
}
fmi2Status fmi2DoStep(fmi2Component c, double t, double h, fmi2Boolean no_prior) {
    (void)no_prior;
    Arm *arm = c;
    return integrate(arm, t, t + h);
}
