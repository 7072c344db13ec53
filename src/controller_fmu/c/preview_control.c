/* PreviewControl: Kajita (2003) ZMP preview control with integral action (Katayama 1985).
 * Python reference: controller_fmu/preview_control.py. */
#include <math.h>
#include <string.h>

#include "block.h"
#include "cart_table.h"
#include "linalg.h"

typedef struct {
    int n;
    double T, h;                    /* sample time, z_c / g */
    double gi, gx[3];               /* integral and state gains */
    double gp[PREVIEW_LENGTH];      /* preview gains Gp_1..Gp_N */
    double P[16];                   /* Riccati solution of the augmented system */
    double x[3];                    /* model state (x, ẋ, ẍ) */
    double error_sum;
    double jerk;
} PreviewData;

size_t model_data_size(void) { return sizeof(PreviewData); }
size_t model_work_size(void) { return 7 * 16 * sizeof(double); /* dare_sda */ }
void model_free(ModelInstance *m) { (void)m; }

fmi2Status model_init(ModelInstance *m) {
    PreviewData *d = (PreviewData *)m->data;
    const double T = m->r[R_sample_time], R = m->r[R_r_input];
    double A[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, B[3], C[3];
    double At[16], Bt[4], Qt[16], K[4], Ac[16], X[4], Xn[4], S;
    size_t i, j;
    int k;

    d->n = m->i[I_horizon];
    d->T = T;
    d->h = m->r[R_com_height] / m->r[R_gravity];
    A[1] = A[5] = T;
    A[2] = T * T / 2;
    B[0] = T * T * T / 6;
    B[1] = T * T / 2;
    B[2] = T;
    C[0] = 1.0;
    C[1] = 0.0;
    C[2] = -d->h;
    /* Ã = [[1, CA], [0, A]], B̃ = [CB; B], Q̃ = diag(q, 0, 0, 0) */
    memset(At, 0, sizeof At);
    memset(Qt, 0, sizeof Qt);
    At[0] = 1.0;
    for (j = 0; j < 3; j++) {
        double ca = 0.0;
        for (i = 0; i < 3; i++) ca += C[i] * A[i * 3 + j];
        At[1 + j] = ca;
        for (i = 0; i < 3; i++) At[(1 + i) * 4 + 1 + j] = A[i * 3 + j];
    }
    Bt[0] = C[0] * B[0] + C[1] * B[1] + C[2] * B[2];
    for (i = 0; i < 3; i++) Bt[1 + i] = B[i];
    Qt[0] = m->r[R_q_error];
    if (dare_sda(4, At, Bt, Qt, R, d->P, (double *)m->work) != 0)
        return block_error(m, "r_input", "the Riccati equation did not converge (q_error %g, r_input %g)",
                           Qt[0], R);
    /* S = R + B̃ᵀPB̃, K = B̃ᵀPÃ / S = [Gi, Gx] */
    for (i = 0; i < 4; i++) {
        X[i] = 0.0;
        for (j = 0; j < 4; j++) X[i] += d->P[i * 4 + j] * Bt[j]; /* P B̃ (P symmetric) */
    }
    S = R;
    for (i = 0; i < 4; i++) S += Bt[i] * X[i];
    for (j = 0; j < 4; j++) {
        K[j] = 0.0;
        for (i = 0; i < 4; i++) K[j] += X[i] * At[i * 4 + j];
        K[j] /= S;
    }
    d->gi = K[0];
    for (j = 0; j < 3; j++) d->gx[j] = K[1 + j];
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) Ac[i * 4 + j] = At[i * 4 + j] - Bt[i] * K[j];
    /* Gp_j = B̃ᵀ X_j / S with X_1 = −P Ĩ and X_{j+1} = Ãcᵀ X_j (so Gp_1 = −Gi). */
    for (i = 0; i < 4; i++) X[i] = -d->P[i * 4];
    memset(d->gp, 0, sizeof d->gp);
    for (k = 0; k < d->n; k++) {
        double s = 0.0;
        for (i = 0; i < 4; i++) s += Bt[i] * X[i];
        d->gp[k] = s / S;
        for (j = 0; j < 4; j++) {
            Xn[j] = 0.0;
            for (i = 0; i < 4; i++) Xn[j] += Ac[i * 4 + j] * X[i];
        }
        memcpy(X, Xn, sizeof X);
    }
    m->r[R_gain_integral] = d->gi;
    for (j = 0; j < 3; j++) m->r[R_gain_state + j] = d->gx[j];
    for (j = 0; j < PREVIEW_LENGTH; j++) m->r[R_gain_preview + j] = d->gp[j];
    memset(d->x, 0, sizeof d->x);
    d->error_sum = 0.0;
    d->jerk = 0.0;
    block_log(m, fmi2OK, "PreviewControl: Gi = %g, Gx = (%g, %g, %g)", d->gi, d->gx[0], d->gx[1],
              d->gx[2]);
    return fmi2OK;
}

void model_outputs(ModelInstance *m) {
    const PreviewData *d = (const PreviewData *)m->data;
    CART_TABLE_OUTPUTS(m, d->x, d->jerk, d->h);
    m->r[R_error_sum] = d->error_sum;
}

fmi2Status model_step(ModelInstance *m, double t, double step) {
    PreviewData *d = (PreviewData *)m->data;
    const double T = d->T;
    const double *preview = &m->r[R_zmp_preview];
    double e, u;
    int j;
    (void)t;
    if (cart_table_check_step(m, step, T) != fmi2OK) return fmi2Error;
    if (m->b[B_use_feedback]) {
        CART_TABLE_TAKE_MEASURED(m, d->x);
        e = m->r[R_zmp_meas] - m->r[R_zmp_ref];
    } else {
        e = cart_table_zmp(d->x, d->h) - m->r[R_zmp_ref];
    }
    d->error_sum += e;
    u = -d->gi * d->error_sum - (d->gx[0] * d->x[0] + d->gx[1] * d->x[1] + d->gx[2] * d->x[2]);
    for (j = 0; j < d->n; j++) u -= d->gp[j] * preview[j];
    cart_table_step(d->x, T, u);
    d->jerk = u;
    return fmi2OK;
}
