"""PreviewControl reference: Kajita's (2003) ZMP preview control with integral action.

The optimal preview servo of Katayama et al. (1985) on the cart-table model:

u_k = −Gi·Σ_{i≤k} e_i − Gx·x_k − Σ_{j=1..N} Gp_j·p_ref(k+j),  e_i = C x_i − p_ref(i).
The gains come from the DARE of the augmented (incremental) system
x̃ = (e_k, Δx_k), Ã = [[1, CA], [0, A]], B̃ = [CB; B], Q̃ = diag(q_error, 0, 0, 0), R = r_input.

feedback: off (the model state), replace (the measured state and the measured ZMP), or
anchored: the measured x, ẋ with the model's own acceleration a_c, the error from the ZMP of
that state, and the disturbance d = com_ax_meas − (com_ax commanded over the last step) as a
known constant acceleration over the horizon, x_{k+1} = A x_k + B u_k + E d with
E = (T²/2, T, 0): the optimal preview of that exogenous input adds −Gd·d to the jerk,
Gd = Σ_{j=1..N} B̃ᵀ (Ãcᵀ)^{j−1} P Ẽ / (R + B̃ᵀPB̃), Ẽ = (CE; E) (the same recursion as the
preview gains, truncated at the horizon). The command is (x_meas, ẋ_meas, a_c + u·T/2);
while `pivoting` the model state is used and d = 0.
"""

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import control
import numpy as np

from controller_fmu.cart_table import CartTable
from controller_fmu.mpc import check_feedback_gain, check_step
from controller_fmu.reference import CoMGenerator, observe_offset
from controller_fmu.servo_loop import Servo, feedback_mode, loop_matrix, spectral_radius
from controller_fmu.spec import Feedback, starts

_STARTS = starts("PreviewControl")


def augmented_system(model: CartTable) -> tuple[np.ndarray, np.ndarray]:
    """Katayama's augmented pair (Ã, B̃) of the cart-table model."""
    A, B, C = model.A, model.B, model.C
    At = np.block([[np.eye(1), C @ A], [np.zeros((3, 1)), A]])
    Bt = np.vstack([C @ B, B])
    return At, Bt


def preview_gains(
    model: CartTable, q_error: float, r_input: float, horizon: int, decay: float = 1.0
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float]:
    """Return (Gi, Gx (3,), Gp (horizon,), P (4×4), Gd) from python-control's dare.

    Gd is for a disturbance d·decay^j j samples ahead.
    """
    At, Bt = augmented_system(model)
    Qt = np.diag([q_error, 0.0, 0.0, 0.0])
    R = np.array([[r_input]])
    P, _, _ = control.dare(At, Bt, Qt, R)
    S = (R + Bt.T @ P @ Bt)[0, 0]
    K = (Bt.T @ P @ At)[0] / S  # [Gi, Gx]
    Ac = At - Bt @ K[None, :]
    Gp = np.empty(horizon)
    X = -P[:, 0]  # −P·Ĩ, Ĩ = (1, 0, 0, 0)
    T = model.sample_time
    E = np.array([T * T / 2, T, 0.0])
    Y = P @ np.concatenate([model.C @ E, E])  # P·Ẽ
    Gd = 0.0
    weight = 1.0  # decay^j
    for j in range(horizon):
        Gp[j] = (Bt[:, 0] @ X) / S  # Gp_1 = −Gi
        Gd += weight * (Bt[:, 0] @ Y) / S
        weight *= decay
        X = Ac.T @ X
        Y = Ac.T @ Y
    return float(K[0]), K[1:].copy(), Gp, P, float(Gd)


@dataclass
class PreviewControl(CoMGenerator):
    """Kajita's ZMP preview servo on the cart-table model (the PreviewControl FMU's oracle).

    Parameters
    ----------
    com_height : float
        CoM height z_c (m).
    gravity : float
        Gravitational acceleration g (m/s²).
    horizon : int
        Number N of preview samples used, 1..PREVIEW_LENGTH.
    q_error : float
        LQ weight Q on the ZMP tracking error (> 0).
    r_input : float
        LQ weight R on the jerk increment (> 0).
    feedback : str or int
        "off", "replace" or "anchored" (or 0, 1, 2), as for `Mpc`.
    feedback_gain : float
        Anchored: the gain L in [0, 1] toward the measured x, ẋ.
    disturbance_decay : float
        Anchored: the disturbance j samples ahead is d·disturbance_decay^j, in [0, 1].
    servo_freq, servo_damping, servo_substeps : float, float, int
        The servo model of the loop analysis (Hz, 1, substeps per step).
    sample_time : float
        Sample time T (s); the communication step must equal it.
    state : numpy.ndarray
        Model state (x, ẋ, ẍ) to start from.
    error_sum, com_jerk, disturbance_acc, command_acc : float
        The integral action's state and the outputs of the last step, 0 at the start.

    Raises
    ------
    ValueError
        A horizon outside 1..PREVIEW_LENGTH, q_error or r_input ≤ 0, an unknown feedback,
        feedback_gain or disturbance_decay outside [0, 1], or a bad servo model.

    Examples
    --------
    >>> from controller_fmu import PREVIEW_LENGTH
    >>> pc = PreviewControl()
    >>> out = pc.step({"zmp_ref": 0.02, "zmp_preview": np.full(PREVIEW_LENGTH, 0.02)})
    >>> round(out["error_sum"], 12), out["loop_stable"]
    (-0.02, True)
    """

    q_error: float = _STARTS["q_error"]
    r_input: float = _STARTS["r_input"]
    disturbance_decay: float = _STARTS["disturbance_decay"]  # disturbance j ahead: d·decay^j
    error_sum: float = 0.0
    BLOCK: ClassVar[str] = "PreviewControl"

    def __post_init__(self) -> None:
        """Check the parameters, solve the DARE for the gains, start the inputs."""
        self._init_inputs()
        CartTable.check_horizon(self.horizon)
        if not self.q_error > 0 or not self.r_input > 0:
            raise ValueError("q_error and r_input must be > 0")
        self.mode = feedback_mode(self.feedback)
        check_feedback_gain(self.feedback_gain)
        if self.mode == Feedback.OBSERVER:
            self.check_observer()
        if not 0.0 <= self.disturbance_decay <= 1.0:
            raise ValueError(f"disturbance_decay must be in [0, 1], got "
                             f"{self.disturbance_decay!r}")
        self.servo = Servo(self.servo_freq, self.servo_damping, self.servo_substeps)
        self.model = CartTable(self.com_height, self.gravity, self.sample_time)
        (self.gain_integral, self.gain_state, self.gain_preview, self.riccati,
         self.gain_disturbance) = preview_gains(self.model, self.q_error, self.r_input,
                                                self.horizon, self.disturbance_decay)
        self.state = np.asarray(self.state, dtype=float).copy()
        self.command = self.state.copy()

    def _jerk(self, error_sum: float, x: np.ndarray, preview: np.ndarray, d: float) -> float:
        return float(-self.gain_integral * error_sum - self.gain_state @ x
                     - self.gain_preview @ preview - self.gain_disturbance * d)

    def loop_step(self, z: np.ndarray) -> np.ndarray:
        """Map one step of the linearised loop with the servo model, reference at zero.

        z = plant (x, v, a_meas), then off: model (x, v, a), the error sum; replace: the
        error sum; anchored: (a_c, com_ax cmd, the error sum, model x, model v); observer:
        (a_c, disturbance_acc, the error sum, model x, model v). The measured ZMP (CoP) of
        replace and observer is modelled as x − h·a_meas.
        """
        A, B, T, h = self.model.A, self.model.B[:, 0], self.sample_time, self.model.C[0, 2]
        zero = np.zeros(self.horizon)
        E = z[-1]
        if self.mode == Feedback.OFF:
            m = z[3:6]
            E += self.model.zmp(m)
            m = A @ m + B * self._jerk(E, m, zero, 0.0)
            return np.concatenate([self.servo.step(z, m, T), m, [E]])
        if self.mode == Feedback.REPLACE:
            s = z[:3]
            E += s[0] + h * s[2]
            cmd = A @ s + B * self._jerk(E, s, zero, 0.0)
            return np.concatenate([self.servo.step(z, cmd, T), [E]])
        E = z[5]
        L = self.feedback_gain
        s = np.array([(1.0 - L) * z[6] + L * z[0], (1.0 - L) * z[7] + L * z[1], z[3]])
        if self.mode == Feedback.OBSERVER:
            L = self.observer_position_gain
            s = np.array([(1.0 - L) * z[6] + L * z[0], (1.0 - L) * z[7] + L * z[1], z[3]])
            zc = -h  # z_c/g
            d = observe_offset(z[4], self.observer_gain, z[0] - zc * z[2], z[6], z[3], zc)
            E += self.model.zmp(s) + zc * d
            u = self._jerk(E, s, zero, 0.0)
            cmd = np.array([s[0], s[1], z[3] + u * T / 2])
            m = A @ s + B * u
            return np.concatenate([self.servo.step(z, cmd, T), [m[2], d, E], m[:2]])
        E += self.model.zmp(s)
        u = self._jerk(E, s, zero, z[2] - z[4])
        cmd = np.array([s[0], s[1], z[3] + u * T / 2])
        m = A @ s + B * u
        return np.concatenate([self.servo.step(z, cmd, T), [m[2], cmd[2], E], m[:2]])

    @property
    def loop_size(self) -> int:
        """Dimension of the loop state of loop_step."""
        return (7, 4, 8, 8)[self.mode]

    @property
    def nominal_spectral_radius(self) -> float:
        """Largest eigenvalue modulus of the closed augmented system Ãc = Ã − B̃·[Gi, Gx]."""
        At, Bt = augmented_system(self.model)
        K = np.concatenate([[self.gain_integral], self.gain_state])
        return spectral_radius(At - Bt @ K[None, :])

    @cached_property
    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus of the loop with the servo model; < 1 means stable."""
        return spectral_radius(loop_matrix(self.loop_step, self.loop_size))

    def do_step(self, h: float) -> None:
        """Advance one sample h = sample_time (s) with the inputs set."""
        check_step(h, self.sample_time)
        i = self.inputs
        measured = np.array([i["com_x_meas"], i["com_vx_meas"], i["com_ax_meas"]])
        lag = self.preview_lag()
        preview = self.aligned("zmp_preview", lag)[: self.horizon]
        # the reference now, ref(t): zmp_ref, or (lag 1) the last step's zmp_ref
        zmp_ref = self.last_first.get("zmp_ref", i["zmp_ref"]) if lag else i["zmp_ref"]
        self.last_first["zmp_ref"] = i["zmp_ref"]
        anchored = self.mode in (Feedback.ANCHORED, Feedback.OBSERVER)
        if self.mode == Feedback.OBSERVER:
            # the ZMP offset d·z_c/g enters the error, so the integral action makes the
            # model ZMP plus the offset track the reference; no preview term
            state = self.observe(measured, i["zmp_meas"], self.state, i["pivoting"])
            error = (self.model.zmp(state) + self.com_height / self.gravity
                     * self.disturbance_acc - zmp_ref)
        elif self.mode == Feedback.REPLACE:
            self.disturbance_acc = 0.0
            state = measured
            error = i["zmp_meas"] - zmp_ref
        else:
            self.disturbance_acc = 0.0
            state = self.state
            if self.mode == Feedback.ANCHORED and not i["pivoting"]:
                self.disturbance_acc = float(measured[2] - self.command_acc)
                L = self.feedback_gain
                state = np.array([(1.0 - L) * self.state[0] + L * measured[0],
                                  (1.0 - L) * self.state[1] + L * measured[1],
                                  self.state[2]])
            error = self.model.zmp(state) - zmp_ref
        self.error_sum += error
        self.com_jerk = self._jerk(self.error_sum, state, preview,
                                   0.0 if self.mode == Feedback.OBSERVER
                                   else self.disturbance_acc)
        if anchored:
            self.command = np.array([state[0], state[1],
                                     state[2] + self.com_jerk * self.sample_time / 2])
            self.command_acc = float(self.command[2])
        self.state = self.model.step(state, self.com_jerk)
        if not anchored:
            self.command = self.state.copy()
        self.time += h

    def outputs(self) -> dict[str, float]:
        """Return the outputs by FMI name.

        com_x (m), com_vx (m/s), com_ax (m/s²) (the command), com_jerk (m/s³), zmp (m, of
        the model state after the step), error_sum (m), disturbance_acc (m/s²), loop_stable.
        """
        out = self.model.outputs(self.command, self.com_jerk)
        out["zmp"] = self.model.zmp(self.state)
        force = self.mass * self.disturbance_acc if self.mode == Feedback.OBSERVER else 0.0
        return out | {"error_sum": self.error_sum, "disturbance_acc": self.disturbance_acc,
                      "disturbance_force": force, "loop_stable": self.spectral_radius < 1.0}
