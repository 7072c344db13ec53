"""Stabilizer: DCM tracking with ZMP compliance, the C FMU against its numpy reference and
against the law's own properties (the desired CoP from the DCM error, the clamp to the
support, the correction's rate, the hold while pivoting)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from controller_fmu import Stabilizer
from orchestrator.instance import FmuInstance
from tests.controller_helpers import step_through
from tests.paths import fmu_file

OUTPUTS = ("com_x_cmd", "com_vx_cmd", "com_ax_cmd", "cop_desired", "dcm", "dcm_ref",
           "com_correction")
OMEGA = math.sqrt(9.81 / 0.26)


def random_inputs(n: int, seed: int) -> list[dict]:
    """A generator's command, a measured state near it, a CoP, a support that sometimes
    clamps, pivoting spells."""
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(size=(n, 6)), axis=0) * [1e-3, 1e-2, 1e-1, 1e-3, 1e-2, 1e-3]
    steps = []
    for k in range(n):
        x, v, a, dx, dv, p = walk[k]
        steps.append({"com_x_in": x, "com_vx_in": v, "com_ax_in": a, "disturbance_acc": 0.1 * p,
                      "com_x_meas": x + dx, "com_vx_meas": v + dv, "zmp_meas": x + p,
                      "support_min": x - 0.03 + (0.02 if k % 50 < 10 else 0.0),
                      "support_max": x + 0.04, "pivoting": 100 <= k < 130})
    return steps


@pytest.mark.parametrize("params", [{}, {"dcm_integral_gain": 2.0, "max_correction": 0.005},
                                    {"dcm_gain": 0.5, "zmp_margin": 0.0}])
def test_c_matches_reference(params: dict) -> None:
    inputs = random_inputs(400, 4)
    with FmuInstance(fmu_file("Stabilizer")) as fmu:
        fmu.initialize(params)
        c = step_through(fmu, inputs, OUTPUTS)
        assert not fmu.errors(), fmu.errors()
    py = step_through(Stabilizer(**params), inputs, OUTPUTS)
    for out in OUTPUTS:
        np.testing.assert_allclose(c[out], py[out], rtol=1e-9, atol=1e-12, err_msg=out)
    assert np.ptp(c["com_correction"]) > 1e-3
    held = np.diff(c["com_correction"])[100:129]  # the correction after steps 101..129
    np.testing.assert_array_equal(held, 0.0)


def test_the_law_from_its_inputs() -> None:
    """Independently of the reference: the DCMs, the desired CoP p_ref + k·(ξ − ξ_ref)
    (unclamped, then clamped to the support less the margin), p_ref the generator's ZMP plus
    the offset its disturbance estimate expects, and the correction's rate
    k_c·(p_d − p_meas) in com_vx_cmd, integrated into com_correction."""
    with FmuInstance(fmu_file("Stabilizer")) as fmu:
        fmu.initialize({})
        inputs = {"com_x_in": 0.01, "com_vx_in": 0.05, "com_ax_in": 0.3,
                  "com_x_meas": 0.012, "com_vx_meas": 0.04, "zmp_meas": 0.0,
                  "support_min": -0.03, "support_max": 0.04}
        fmu.set(inputs)
        out = fmu.get_many(OUTPUTS)
        xi_ref, xi = 0.01 + 0.05 / OMEGA, 0.012 + 0.04 / OMEGA
        p_d = 0.01 - 0.3 / OMEGA**2 + 2.0 * (xi - xi_ref)
        assert out["dcm"] == pytest.approx(xi, abs=1e-15)
        assert out["dcm_ref"] == pytest.approx(xi_ref, abs=1e-15)
        assert out["cop_desired"] == pytest.approx(p_d, abs=1e-15)
        assert out["com_vx_cmd"] == pytest.approx(0.05 + 0.2 * p_d, abs=1e-15)
        fmu.do_step(0.01)
        assert fmu.get("com_correction") == pytest.approx(0.01 * 0.2 * p_d, abs=1e-15)
        fmu.set({"disturbance_acc": 0.5})  # an expected CoP offset moves the reference CoP
        assert fmu.get("cop_desired") == pytest.approx(p_d + 0.5 / OMEGA**2, abs=1e-15)
        fmu.set({"com_x_meas": 0.1})  # a DCM far ahead: the CoP clamps at the toe
        assert fmu.get("cop_desired") == pytest.approx(0.04 - 0.002, abs=1e-15)


@pytest.mark.parametrize(("name", "value"), [("dcm_gain", 0.0), ("dcm_gain", -1.0),
                                             ("compliance_gain", 0.0)])
def test_a_gain_not_above_zero_is_refused_by_name(name: str, value: float) -> None:
    with FmuInstance(fmu_file("Stabilizer")) as fmu:
        with pytest.raises(FMICallException):
            fmu.initialize({name: value})
        assert any(name in e for e in fmu.errors()), fmu.errors()
    with pytest.raises(ValueError, match=name):
        Stabilizer(**{name: value})


def test_direct_feedthrough_is_declared() -> None:
    """The commands react to the generator's command and the measurements at the same
    instant, and the modelDescription says which inputs each output depends on."""
    md = read_model_description(str(fmu_file("Stabilizer")))
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert deps["com_x_cmd"] == {"com_x_in"}
    assert {"com_x_meas", "com_vx_meas", "zmp_meas", "com_x_in"} <= deps["com_vx_cmd"]
    assert deps["com_correction"] == set()
