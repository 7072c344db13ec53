"""GaitPlanner reference: a sagittal footstep plan turned into a ZMP reference (m) over time (s).

The plan: both ankles start at x = 0. From t_start on, step s = 1..n_steps lasts step_time;
the right foot swings on odd steps, the left on even ones, and step s lands at x = s·step_length.
Each step starts with double_support_time of double support, during which the ZMP reference
moves linearly from the previous stance ankle to the new stance ankle; it then stays on that
ankle for the single-support rest of the step while the swing foot follows a cosine profile in x
and a half-sine of height swing_height in z. After the last step a final double support moves
the ZMP to the midpoint of both ankles, where it stays.
"""

from dataclasses import dataclass

import numpy as np

from controller_fmu.spec import PREVIEW_LENGTH, TIME_EPS, Stance, starts

_STARTS = starts("GaitPlanner")  # the parameters' defaults: blocks/GaitPlanner.toml


@dataclass(frozen=True)
class GaitPlanner:
    """A sagittal footstep plan as a function of time (the GaitPlanner FMU's oracle).

    A pure function of time without inputs: `outputs` at t (keyed by FMI names, the previews
    as arrays under their base names) is what the FMU gives at communication point t; `at`
    evaluates the plan at many times at once.

    Parameters
    ----------
    step_length : float
        Distance between consecutive footholds along x (m).
    step_time : float
        Duration of one step (s), > 0.
    double_support_time : float
        Double-support part of each step (s), in [0, step_time).
    n_steps : int
        Number of steps, ≥ 0; the right foot swings on odd steps.
    t_start : float
        Time the first step begins (s).
    heel_x, toe_x : float
        Sole edges relative to the ankle (m), heel_x < toe_x.
    swing_height : float
        Peak sole height of the swing foot (m).
    sample_time : float
        Spacing T of the preview samples (s).

    Raises
    ------
    ValueError
        step_time ≤ 0, double_support_time outside [0, step_time), n_steps < 0,
        heel_x ≥ toe_x or sample_time ≤ 0.

    Examples
    --------
    >>> plan = GaitPlanner().outputs(1.2)
    >>> Stance(plan["stance"]).name, len(plan["zmp_preview"]) == PREVIEW_LENGTH
    ('LEFT', True)
    """

    step_length: float = _STARTS["step_length"]
    step_time: float = _STARTS["step_time"]
    double_support_time: float = _STARTS["double_support_time"]
    n_steps: int = _STARTS["n_steps"]
    t_start: float = _STARTS["t_start"]
    heel_x: float = _STARTS["heel_x"]
    toe_x: float = _STARTS["toe_x"]
    swing_height: float = _STARTS["swing_height"]
    sample_time: float = _STARTS["sample_time"]

    def __post_init__(self) -> None:
        """Check the plan's parameters."""
        if not self.step_time > 0:
            raise ValueError("step_time must be > 0")
        if not 0 <= self.double_support_time < self.step_time:
            raise ValueError("double_support_time must be in [0, step_time)")
        if self.n_steps < 0:
            raise ValueError("n_steps must be >= 0")
        if not self.heel_x < self.toe_x:
            raise ValueError("heel_x must be < toe_x")
        if not self.sample_time > 0:
            raise ValueError("sample_time must be > 0")

    def at(self, t: np.ndarray | float) -> dict[str, np.ndarray]:
        """Return the plan at time(s) t (s), each entry an array shaped like t.

        zmp_ref, support_min_x, support_max_x, stance, left_foot_x, left_foot_z, right_foot_x,
        right_foot_z.
        """
        t = np.asarray(t, dtype=float)
        L, Ts, Tds, n = self.step_length, self.step_time, self.double_support_time, self.n_steps
        tau = t - self.t_start
        started = tau + TIME_EPS >= 0
        # s: 1-based index of the step under way (0 before the start, n + 1 after the end).
        s = np.where(started, np.floor((tau + TIME_EPS) / Ts) + 1, 0.0)
        s = np.minimum(s, n + 1)
        phi = np.maximum(tau - (s - 1) * Ts, 0.0)  # time into step s
        walking = (s >= 1) & (s <= n)
        odd = np.mod(s, 2) == 1  # right foot swings on odd steps

        # Ankle positions at the start of step s: the last foot to land did so at (s-1)·L,
        # the other one at (s-2)·L (never behind 0).
        last = np.maximum(s - 1, 0) * L
        other = np.maximum(s - 2, 0) * L
        # Before step s, the right foot is the last to land when s - 1 is odd, i.e. s even.
        right0 = np.where(odd, other, last)
        left0 = np.where(odd, last, other)

        single = walking & (phi + TIME_EPS >= Tds)
        sigma = np.clip((phi - Tds) / (Ts - Tds), 0.0, 1.0)
        lift = (1.0 - np.cos(np.pi * sigma)) / 2.0
        swing_x = other + (s * L - other) * lift
        swing_z = self.swing_height * np.sin(np.pi * sigma)
        right_x = np.where(single & odd, swing_x, right0)
        left_x = np.where(single & ~odd, swing_x, left0)
        right_z = np.where(single & odd, swing_z, 0.0)
        left_z = np.where(single & ~odd, swing_z, 0.0)

        # ZMP: from the previous support point to the new one during double support.
        final = s == n + 1
        target = np.where(final, (last + other) / 2.0, last)
        origin = np.where(s <= 1, 0.0, other)
        ramp = np.ones_like(phi) if Tds == 0 else np.clip(phi / Tds, 0.0, 1.0)
        zmp = np.where(s == 0, 0.0, origin + (target - origin) * ramp)

        stance = np.where(single, np.where(odd, Stance.LEFT, Stance.RIGHT), Stance.DOUBLE)
        stance_x = np.where(odd, left_x, right_x)
        lo = np.where(single, stance_x, np.minimum(left_x, right_x)) + self.heel_x
        hi = np.where(single, stance_x, np.maximum(left_x, right_x)) + self.toe_x
        return {
            "zmp_ref": zmp,
            "support_min_x": lo,
            "support_max_x": hi,
            "stance": stance.astype(int),
            "left_foot_x": left_x,
            "left_foot_z": left_z,
            "right_foot_x": right_x,
            "right_foot_z": right_z,
        }

    def outputs(self, t: float, horizon: int = PREVIEW_LENGTH) -> dict[str, np.ndarray | float]:
        """All outputs at time t (s), with previews at t + j·sample_time, j = 1..horizon."""
        now = self.at(t)
        ahead = self.at(t + np.arange(1, horizon + 1) * self.sample_time)
        out: dict[str, np.ndarray | float] = {k: v[()] for k, v in now.items()}
        out["plan_time"] = float(t)
        out["zmp_preview"] = ahead["zmp_ref"]
        out["support_min_preview"] = ahead["support_min_x"]
        out["support_max_preview"] = ahead["support_max_x"]
        return out

    @property
    def duration(self) -> float:
        """Time (s) at which the final double support has ended."""
        return self.t_start + self.n_steps * self.step_time + self.double_support_time
