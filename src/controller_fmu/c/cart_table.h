/* The cart-table model shared by Mpc and PreviewControl: state (x, ẋ, ẍ), jerk input u,
 * x_{k+1} = A x_k + B u_k (zero-order hold over T), ZMP p = x − h·ẍ with h = z_c / g. */
#ifndef CART_TABLE_H
#define CART_TABLE_H

#include <math.h>

#include "block.h"

/* Advance the state x[3] by one sample T under jerk u. */
static inline void cart_table_step(double x[3], double T, double u) {
    const double x0 = x[0] + T * x[1] + T * T / 2 * x[2] + T * T * T / 6 * u;
    const double x1 = x[1] + T * x[2] + T * T / 2 * u;
    x[2] = x[2] + T * u;
    x[1] = x1;
    x[0] = x0;
}

/* The ZMP of state x for h = z_c / g. */
static inline double cart_table_zmp(const double x[3], double h) { return x[0] - h * x[2]; }

/* The outputs every CoM generator has (the interface contract: com_x, com_vx, com_ax,
 * com_jerk, zmp), from state x, the last jerk and h; the including block's model_vars.h
 * defines their value references. */
#define CART_TABLE_OUTPUTS(m, x, jerk, h)          \
    do {                                           \
        (m)->r[R_com_x] = (x)[0];                  \
        (m)->r[R_com_vx] = (x)[1];                 \
        (m)->r[R_com_ax] = (x)[2];                 \
        (m)->r[R_com_jerk] = (jerk);               \
        (m)->r[R_zmp] = cart_table_zmp((x), (h));  \
    } while (0)

/* A CoM generator steps exactly one sample: refuse any other communication step. */
static inline fmi2Status cart_table_check_step(ModelInstance *m, double step, double T) {
    if (fabs(step - T) > 1e-9 * T)
        return block_error(m, "sample_time", "communication step %g s differs from %g s", step,
                           T);
    return fmi2OK;
}

/* With use_feedback, replace the model state x by the measured CoM state inputs. */
#define CART_TABLE_TAKE_MEASURED(m, x)          \
    do {                                        \
        (x)[0] = (m)->r[R_com_x_meas];          \
        (x)[1] = (m)->r[R_com_vx_meas];         \
        (x)[2] = (m)->r[R_com_ax_meas];         \
    } while (0)

#endif
