/* Mpc: Wieber (2006) linear MPC on the cart-table model, unconstrained closed form.
 * Python reference: controller_fmu/mpc.py. */
#include <math.h>
#include <string.h>

#include "block.h"
#include "cart_table.h"
#include "linalg.h"

typedef struct {
    int n;                          /* horizon N */
    double A[9], B[3], h;           /* cart-table model, h = z_c / g */
    double kref[PREVIEW_LENGTH];    /* u_k = kref · zmp_preview − kx · x_k */
    double kx[3];
    double rho;                     /* spectral radius of A − B kx */
    double x[3];                    /* model state (x, ẋ, ẍ) */
    double jerk;                    /* jerk applied over the last step */
} MpcData;

#define N_MAX PREVIEW_LENGTH

size_t model_data_size(void) { return sizeof(MpcData); }
size_t model_work_size(void) { return (2 * N_MAX * N_MAX + N_MAX) * sizeof(double); }

fmi2Status model_init(ModelInstance *m) {
    MpcData *d = (MpcData *)m->data;
    double *Pu = (double *)m->work, *H = Pu + N_MAX * N_MAX, *y = H + N_MAX * N_MAX;
    const double T = m->r[R_sample_time], alpha = m->r[R_jerk_weight];
    const int n = m->i[I_horizon];
    const size_t N = (size_t)n;
    double Acl[9];
    size_t i, j, k;

    d->n = n;
    d->h = m->r[R_com_height] / m->r[R_gravity];
    memset(d->A, 0, sizeof d->A);
    d->A[0] = d->A[4] = d->A[8] = 1.0;
    d->A[1] = d->A[5] = T;
    d->A[2] = T * T / 2;
    d->B[0] = T * T * T / 6;
    d->B[1] = T * T / 2;
    d->B[2] = T;

    /* Pu (N×N, lower triangular): (1 + 3d + 3d²) T³/6 − T h with d = j − i. */
    for (j = 0; j < N; j++)
        for (i = 0; i < N; i++) {
            const double dd = (double)j - (double)i;
            Pu[j * N + i] = j >= i ? (1 + 3 * dd + 3 * dd * dd) * T * T * T / 6 - T * d->h : 0.0;
        }
    /* H = Puᵀ Pu + alpha I */
    mat_tmul(N, N, N, Pu, Pu, H);
    for (i = 0; i < N; i++) H[i * N + i] += alpha;
    if (cholesky(N, H) != 0)
        return block_error(m, "jerk_weight", "Pu'Pu + jerk_weight*I is not positive definite");
    /* kref = Pu H⁻¹ e1: the first row of H⁻¹ Puᵀ. */
    memset(y, 0, N * sizeof *y);
    y[0] = 1.0;
    cholesky_solve(N, H, y);
    memset(d->kref, 0, sizeof d->kref);
    for (j = 0; j < N; j++) {
        double s = 0.0;
        for (i = 0; i <= j; i++) s += Pu[j * N + i] * y[i];
        d->kref[j] = s;
    }
    /* kx = kref · Px, with row j of Px = (1, jT, j²T²/2 − h), j = 1..N. */
    d->kx[0] = d->kx[1] = d->kx[2] = 0.0;
    for (j = 0; j < N; j++) {
        const double jj = (double)(j + 1);
        d->kx[0] += d->kref[j];
        d->kx[1] += d->kref[j] * jj * T;
        d->kx[2] += d->kref[j] * (jj * jj * T * T / 2 - d->h);
    }
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) Acl[i * 3 + k] = d->A[i * 3 + k] - d->B[i] * d->kx[k];
    d->rho = spectral_radius3(Acl);
    memset(d->x, 0, sizeof d->x);
    d->jerk = 0.0;
    for (j = 0; j < PREVIEW_LENGTH; j++) m->r[R_gain_ref + j] = d->kref[j];
    for (k = 0; k < 3; k++) m->r[R_gain_state + k] = d->kx[k];
    m->r[R_spectral_radius] = d->rho;
    if (!(d->rho < 1.0)) {
        block_log(m, fmi2Warning,
                  "Mpc: the receding-horizon loop is unstable: spectral radius %.6f >= 1 "
                  "(jerk_weight %g, horizon %d); the model CoM will diverge",
                  d->rho, alpha, n);
        return fmi2Warning;
    }
    block_log(m, fmi2OK, "Mpc: spectral radius of the nominal closed loop %.6f", d->rho);
    return fmi2OK;
}

void model_outputs(ModelInstance *m) {
    const MpcData *d = (const MpcData *)m->data;
    CART_TABLE_OUTPUTS(m, d->x, d->jerk, d->h);
    m->b[B_loop_stable] = d->rho < 1.0;
}

fmi2Status model_step(ModelInstance *m, double t, double step) {
    MpcData *d = (MpcData *)m->data;
    const double T = m->r[R_sample_time];
    const double *preview = &m->r[R_zmp_preview];
    double u = 0.0;
    int j;
    (void)t;
    if (cart_table_check_step(m, step, T) != fmi2OK) return fmi2Error;
    if (m->b[B_use_feedback]) CART_TABLE_TAKE_MEASURED(m, d->x);
    for (j = 0; j < d->n; j++) u += d->kref[j] * preview[j];
    u -= d->kx[0] * d->x[0] + d->kx[1] * d->x[1] + d->kx[2] * d->x[2];
    cart_table_step(d->x, T, u);
    d->jerk = u;
    return fmi2OK;
}
