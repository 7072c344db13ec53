"""Stabilizer reference: DCM tracking with ZMP compliance (the Stabilizer FMU's oracle).

After Englsberger, Ott, Albu-Schäffer (2015), "Three-dimensional bipedal walking control
based on divergent component of motion", and Kajita et al. (2010), "Biped walking
stabilization based on linear inverted pendulum tracking" (ZMP compliance), in the sagittal
plane. ω = √(g/z_c); from the CoM generator's command (x_in, ẋ_in, ẍ_in) the reference DCM
ξ_ref = x_in + ẋ_in/ω and CoP p_ref = x_in − (ẍ_in − d)/ω², d the generator's disturbance
estimate (its disturbance_acc: the CoP offset it expects, feedback observer); from the
plant the measured DCM ξ = x_meas + ẋ_meas/ω. The desired CoP

    p_d = clamp(p_ref + k_ξ·(ξ − ξ_ref) + clamp(k_i·I, ±c_max), support_min + m, support_max − m),

I = ∫(ξ − ξ_ref)dt. A position-controlled robot realises it through its CoM: the command is
corrected by c, ċ = k_c·(p_d − p_meas) (the CoP follows the CoM there), |c| ≤ c_max
(`max_correction`); while a sole pivots c and I are held. Outputs react to the inputs at
the same instant (direct feedthrough).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from controller_fmu.mpc import check_step
from controller_fmu.reference import Reference
from controller_fmu.spec import starts

_STARTS = starts("Stabilizer")


def _clamp(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


@dataclass
class Stabilizer(Reference):
    """DCM tracking with ZMP compliance, driven by FMI names (see controller_fmu.reference).

    Parameters
    ----------
    com_height, gravity : float
        z_c (m) and g (m/s²) of the linear inverted pendulum.
    dcm_gain : float
        k_ξ (1), > 0.
    dcm_integral_gain : float
        k_i (1/s), ≥ 0.
    compliance_gain : float
        k_c (1/s), > 0.
    max_correction : float
        Bound (m) on the CoM correction and on the integral's CoP share.
    zmp_margin : float
        Distance (m) the desired CoP keeps inside the support.
    sample_time : float
        T (s); the communication step must equal it.
    correction, integral : float
        The state: c (m) and I (m·s), 0 at the start.

    Raises
    ------
    ValueError
        dcm_gain, compliance_gain, com_height, gravity, max_correction or sample_time ≤ 0,
        or dcm_integral_gain, zmp_margin < 0 (the message names it).
    """

    com_height: float = _STARTS["com_height"]
    gravity: float = _STARTS["gravity"]
    dcm_gain: float = _STARTS["dcm_gain"]
    dcm_integral_gain: float = _STARTS["dcm_integral_gain"]
    compliance_gain: float = _STARTS["compliance_gain"]
    max_correction: float = _STARTS["max_correction"]
    zmp_margin: float = _STARTS["zmp_margin"]
    sample_time: float = _STARTS["sample_time"]
    correction: float = 0.0
    integral: float = 0.0
    BLOCK: ClassVar[str] = "Stabilizer"

    def __post_init__(self) -> None:
        """Check the gains and start the inputs at their start values."""
        for name in ("dcm_gain", "compliance_gain", "com_height", "gravity", "max_correction",
                     "sample_time"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("dcm_integral_gain", "zmp_margin"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        self._init_inputs()

    def law(self) -> dict[str, float]:
        """Return ω (1/s), dcm, dcm_ref, cop_desired (m) and the correction's rate (m/s)."""
        i, cap = self.inputs, self.max_correction
        omega = math.sqrt(self.gravity / self.com_height)
        dcm = i["com_x_meas"] + i["com_vx_meas"] / omega
        dcm_ref = i["com_x_in"] + i["com_vx_in"] / omega
        p = (i["com_x_in"] - (i["com_ax_in"] - i["disturbance_acc"]) / (omega * omega)
             + self.dcm_gain * (dcm - dcm_ref)
             + _clamp(self.dcm_integral_gain * self.integral, -cap, cap))
        lo, hi = i["support_min"] + self.zmp_margin, i["support_max"] - self.zmp_margin
        if lo > hi:
            lo = hi = (lo + hi) / 2
        cop = _clamp(p, lo, hi)
        rate = 0.0 if i["pivoting"] else self.compliance_gain * (cop - i["zmp_meas"])
        if (self.correction >= cap and rate > 0) or (self.correction <= -cap and rate < 0):
            rate = 0.0
        return {"omega": omega, "dcm": dcm, "dcm_ref": dcm_ref, "cop_desired": cop,
                "rate": rate}

    def outputs(self) -> dict[str, float]:
        """The commands (m, m/s, m/s²), cop_desired, dcm, dcm_ref, com_correction (m)."""
        i, law = self.inputs, self.law()
        return {"com_x_cmd": i["com_x_in"] + self.correction,
                "com_vx_cmd": i["com_vx_in"] + law["rate"],
                "com_ax_cmd": i["com_ax_in"], "cop_desired": law["cop_desired"],
                "dcm": law["dcm"], "dcm_ref": law["dcm_ref"],
                "com_correction": self.correction}

    def do_step(self, h: float) -> None:
        """Advance c and I over one step h = sample_time (s) with the inputs held."""
        check_step(h, self.sample_time)
        law = self.law()
        self.time += h
        if self.inputs["pivoting"]:
            return
        cap = self.max_correction
        self.correction = _clamp(self.correction + law["rate"] * self.sample_time, -cap, cap)
        self.integral += (law["dcm"] - law["dcm_ref"]) * self.sample_time
