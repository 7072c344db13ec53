"""Mpc reference: Wieber's (2006) linear MPC on the cart-table model, unconstrained closed form.

At step k it minimises  Σ_{j=1..N} (p_{k+j} − zmp_preview[j])² + jerk_weight · Σ_{j=0..N-1} u_{k+j}²
over the jerk sequence U and applies the first jerk (receding horizon).
"""

from dataclasses import dataclass, field

import numpy as np

from controller_fmu.cart_table import CartTable


@dataclass
class Mpc:
    """Receding-horizon ZMP tracking. Lengths in m, times in s, jerk_weight = R/Q in s⁶."""

    com_height: float = 0.26
    gravity: float = 9.81
    horizon: int = 100
    jerk_weight: float = 1e-6
    use_feedback: bool = False
    sample_time: float = 0.01
    state: np.ndarray = field(default_factory=lambda: np.zeros(3))
    com_jerk: float = 0.0

    def __post_init__(self) -> None:
        CartTable.check_horizon(self.horizon)
        if not self.jerk_weight >= 0:
            raise ValueError("jerk_weight must be >= 0")
        self.model = CartTable(self.com_height, self.gravity, self.sample_time)
        Px, Pu = self.model.prediction_matrices(self.horizon)
        H = Pu.T @ Pu + self.jerk_weight * np.eye(self.horizon)
        # First row of (PuᵀPu + αI)⁻¹ Puᵀ: u_k = gain_ref · Zref − gain_state · x_k.
        self.gain_ref = np.linalg.solve(H, Pu.T)[0]
        self.gain_state = self.gain_ref @ Px
        self.state = np.asarray(self.state, dtype=float).copy()

    @property
    def closed_loop(self) -> np.ndarray:
        """Nominal closed-loop state matrix A − B·gain_state (reference held at zero)."""
        return self.model.A - self.model.B @ self.gain_state[None, :]

    @property
    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus of the nominal closed loop; < 1 means stable."""
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_loop))))

    def jerk(self, x: np.ndarray, zmp_preview: np.ndarray) -> float:
        """First optimal jerk (m/s³) from state x and the preview p_ref(k+1..k+N) (m)."""
        return float(self.gain_ref @ zmp_preview[: self.horizon] - self.gain_state @ x)

    def step(self, zmp_preview: np.ndarray, measured: np.ndarray | None = None) -> None:
        """Advance one sample. measured = (x, ẋ, ẍ) replaces the model state if use_feedback."""
        if self.use_feedback:
            if measured is None:
                raise ValueError("use_feedback needs the measured state")
            self.state = np.asarray(measured, dtype=float).copy()
        self.com_jerk = self.jerk(self.state, np.asarray(zmp_preview, dtype=float))
        self.state = self.model.step(self.state, self.com_jerk)

    def outputs(self) -> dict[str, float]:
        """com_x (m), com_vx (m/s), com_ax (m/s²), com_jerk (m/s³), zmp (m), loop_stable."""
        return self.model.outputs(self.state, self.com_jerk) | {
            "loop_stable": self.spectral_radius < 1.0}
