/* Mpc: Wieber (2006) linear MPC on the cart-table model, unconstrained closed form.
 * Python reference: controller_fmu/mpc.py. */
#include "block.h"
#include "cart_table.h"
#include "mpc_core.h"

typedef struct {
    MpcGains g;
    double x[3];                    /* model state (x, ẋ, ẍ) */
    double jerk;                    /* jerk applied over the last step */
} MpcData;

size_t model_data_size(void) { return sizeof(MpcData); }
size_t model_work_size(void) { return MPC_GAINS_SCRATCH * sizeof(double); }
void model_free(ModelInstance *m) { (void)m; }

fmi2Status model_init(ModelInstance *m) {
    MpcData *d = (MpcData *)m->data;
    d->x[0] = d->x[1] = d->x[2] = 0.0;
    d->jerk = 0.0;
    return mpc_gains_init(m, &d->g, (double *)m->work);
}

void model_outputs(ModelInstance *m) {
    const MpcData *d = (const MpcData *)m->data;
    CART_TABLE_OUTPUTS(m, d->x, d->jerk, d->g.h);
    m->b[B_loop_stable] = d->g.rho < 1.0;
}

fmi2Status model_step(ModelInstance *m, double t, double step) {
    MpcData *d = (MpcData *)m->data;
    const double T = m->r[R_sample_time];
    (void)t;
    if (cart_table_check_step(m, step, T) != fmi2OK) return fmi2Error;
    if (m->b[B_use_feedback]) CART_TABLE_TAKE_MEASURED(m, d->x);
    d->jerk = mpc_gains_jerk(&d->g, &m->r[R_zmp_preview], d->x);
    cart_table_step(d->x, T, d->jerk);
    return fmi2OK;
}
