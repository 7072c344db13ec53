"""PreviewControl reference: Kajita's (2003) ZMP preview control with integral action, the
optimal preview servo of Katayama et al. (1985) on the cart-table model.

u_k = −Gi·Σ_{i≤k} e_i − Gx·x_k − Σ_{j=1..N} Gp_j·p_ref(k+j),  e_i = C x_i − p_ref(i).
The gains come from the DARE of the augmented (incremental) system
x̃ = (e_k, Δx_k), Ã = [[1, CA], [0, A]], B̃ = [CB; B], Q̃ = diag(q_error, 0, 0, 0), R = r_input.
"""

from dataclasses import dataclass, field

import control
import numpy as np

from controller_fmu.cart_table import CartTable


def augmented_system(model: CartTable) -> tuple[np.ndarray, np.ndarray]:
    """Katayama's augmented pair (Ã, B̃) of the cart-table model."""
    A, B, C = model.A, model.B, model.C
    At = np.block([[np.eye(1), C @ A], [np.zeros((3, 1)), A]])
    Bt = np.vstack([C @ B, B])
    return At, Bt


def preview_gains(
    model: CartTable, q_error: float, r_input: float, horizon: int
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(Gi, Gx (3,), Gp (horizon,), P (4×4)) from python-control's dare."""
    At, Bt = augmented_system(model)
    Qt = np.diag([q_error, 0.0, 0.0, 0.0])
    R = np.array([[r_input]])
    P, _, _ = control.dare(At, Bt, Qt, R)
    S = (R + Bt.T @ P @ Bt)[0, 0]
    K = (Bt.T @ P @ At)[0] / S  # [Gi, Gx]
    Ac = At - Bt @ K[None, :]
    Gp = np.empty(horizon)
    X = -P[:, 0]  # −P·Ĩ, Ĩ = (1, 0, 0, 0)
    for j in range(horizon):
        Gp[j] = (Bt[:, 0] @ X) / S  # Gp_1 = −Gi
        X = Ac.T @ X
    return float(K[0]), K[1:].copy(), Gp, P


@dataclass
class PreviewControl:
    """ZMP preview servo. Lengths in m, times in s; q_error and r_input are LQ weights."""

    com_height: float = 0.26
    gravity: float = 9.81
    horizon: int = 100
    q_error: float = 1.0
    r_input: float = 1e-6
    use_feedback: bool = False
    sample_time: float = 0.01
    state: np.ndarray = field(default_factory=lambda: np.zeros(3))
    error_sum: float = 0.0
    com_jerk: float = 0.0

    def __post_init__(self) -> None:
        CartTable.check_horizon(self.horizon)
        if not self.q_error > 0 or not self.r_input > 0:
            raise ValueError("q_error and r_input must be > 0")
        self.model = CartTable(self.com_height, self.gravity, self.sample_time)
        self.gain_error, self.gain_state, self.gain_preview, self.riccati = preview_gains(
            self.model, self.q_error, self.r_input, self.horizon
        )
        self.state = np.asarray(self.state, dtype=float).copy()

    def step(
        self,
        zmp_ref: float,
        zmp_preview: np.ndarray,
        measured: np.ndarray | None = None,
        zmp_meas: float | None = None,
    ) -> None:
        """Advance one sample. With use_feedback the measured state (x, ẋ, ẍ) and measured
        ZMP replace the model's."""
        if self.use_feedback:
            if measured is None or zmp_meas is None:
                raise ValueError("use_feedback needs the measured state and ZMP")
            self.state = np.asarray(measured, dtype=float).copy()
            error = zmp_meas - zmp_ref
        else:
            error = self.model.zmp(self.state) - zmp_ref
        self.error_sum += error
        preview = np.asarray(zmp_preview, dtype=float)[: self.horizon]
        self.com_jerk = float(
            -self.gain_error * self.error_sum
            - self.gain_state @ self.state
            - self.gain_preview @ preview
        )
        self.state = self.model.step(self.state, self.com_jerk)

    def outputs(self) -> dict[str, float]:
        """com_x (m), com_vx (m/s), com_ax (m/s²), com_jerk (m/s³), zmp (m), error_sum (m)."""
        return self.model.outputs(self.state, self.com_jerk) | {"error_sum": self.error_sum}
