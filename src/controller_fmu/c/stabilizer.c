/* Stabilizer: DCM tracking (Englsberger, Ott, Albu-Schaeffer 2015) with ZMP compliance
 * (Kajita et al. 2010) on a position-controlled robot. Python reference:
 * controller_fmu/stabilizer.py.
 *
 * omega = sqrt(g / z_c); the reference DCM xi_ref = x_in + v_in / omega and CoP
 * p_ref = x_in - (a_in - d) / omega^2 come from the CoM generator's command and its
 * disturbance estimate d (an offset of the CoP the generator expects, feedback observer), the measured DCM
 * xi = x_meas + v_meas / omega from the plant. The desired CoP is
 *   p_d = clamp(p_ref + k_xi (xi - xi_ref) + k_i I, support_min + margin, support_max - margin)
 * with I the integral of the DCM error (its CoP share bounded by max_correction). The CoM
 * command is corrected by c, which moves at k_c (p_d - p_meas): on a position-controlled
 * robot the CoP follows the CoM, so moving the CoM toward the desired CoP moves the CoP
 * there. c is bounded by max_correction; while a sole pivots c and I are held. */
#include <math.h>

#include "block.h"

typedef struct {
    double correction; /* c (m) */
    double integral;   /* I (m·s) */
} StabData;

size_t model_data_size(void) { return sizeof(StabData); }
size_t model_work_size(void) { return 0; }
void model_free(ModelInstance *m) { (void)m; }

fmi2Status model_init(ModelInstance *m) {
    StabData *d = (StabData *)m->data;
    d->correction = d->integral = 0.0;
    return fmi2OK;
}

static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* omega, the DCMs and the desired CoP from the inputs now and the integral. */
typedef struct {
    double omega, dcm, dcm_ref, cop_desired, rate;
} Law;

static Law law(const ModelInstance *m) {
    const StabData *d = (const StabData *)m->data;
    const double cap = m->r[R_max_correction], margin = m->r[R_zmp_margin];
    double lo = m->r[R_support_min] + margin, hi = m->r[R_support_max] - margin, p;
    Law l;
    l.omega = sqrt(m->r[R_gravity] / m->r[R_com_height]);
    l.dcm = m->r[R_com_x_meas] + m->r[R_com_vx_meas] / l.omega;
    l.dcm_ref = m->r[R_com_x_in] + m->r[R_com_vx_in] / l.omega;
    p = m->r[R_com_x_in] - (m->r[R_com_ax_in] - m->r[R_disturbance_acc]) / (l.omega * l.omega) +
        m->r[R_dcm_gain] * (l.dcm - l.dcm_ref) +
        clamp(m->r[R_dcm_integral_gain] * d->integral, -cap, cap);
    if (lo > hi) lo = hi = (lo + hi) / 2; /* a support narrower than the margins: its middle */
    l.cop_desired = clamp(p, lo, hi);
    /* the correction's rate, zero where the bound or pivoting holds it */
    l.rate = m->b[B_pivoting] ? 0.0 : m->r[R_compliance_gain] * (l.cop_desired - m->r[R_zmp_meas]);
    if ((d->correction >= cap && l.rate > 0.0) || (d->correction <= -cap && l.rate < 0.0)) l.rate = 0.0;
    return l;
}

void model_outputs(ModelInstance *m) {
    const StabData *d = (const StabData *)m->data;
    const Law l = law(m);
    m->r[R_com_x_cmd] = m->r[R_com_x_in] + d->correction;
    m->r[R_com_vx_cmd] = m->r[R_com_vx_in] + l.rate;
    m->r[R_com_ax_cmd] = m->r[R_com_ax_in];
    m->r[R_cop_desired] = l.cop_desired;
    m->r[R_dcm] = l.dcm;
    m->r[R_dcm_ref] = l.dcm_ref;
    m->r[R_com_correction] = d->correction;
}

fmi2Status model_step(ModelInstance *m, double t, double h) {
    StabData *d = (StabData *)m->data;
    const double T = m->r[R_sample_time], cap = m->r[R_max_correction];
    const Law l = law(m);
    (void)t;
    if (fabs(h - T) > 1e-9 * T)
        return block_error(m, "sample_time", "communication step %g s differs from %g s", h, T);
    if (m->b[B_pivoting]) return fmi2OK;
    d->correction = clamp(d->correction + l.rate * T, -cap, cap);
    d->integral += (l.dcm - l.dcm_ref) * T;
    return fmi2OK;
}
