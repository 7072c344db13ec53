"""Preview row j and prediction row j are the same instant, t + j·T, under every master.

GaitPlanner's outputs at communication point t are the plan at t (`plan_time` = t), its
previews at t + j·T. A Gauss-Seidel master steps the planner first, so the generator's step
from t receives the plan at t + T; the generator reads `preview_time` and shifts the
previews back by one sample. Held here: the shift against an aligned feed (the C block and
its reference alike), and on the closed loop of Fig. 5 the model ZMP fitting the reference
best at lag 0 under the Gauss-Seidel and the Jacobi master.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

import orchestrator
from controller_fmu.gait_planner import GaitPlanner
from orchestrator.instance import FmuInstance
from tests.controller_helpers import (
    GENERATOR_OUTPUTS,
    PREVIEW,
    REFERENCES,
    SUPPORT_MAX,
    SUPPORT_MIN,
    T,
    step_through,
)
from tests.paths import ROOT, fmu_file

STEPS = 250


def feed(name: str, lead: int) -> list[dict]:
    """Each step's inputs of generator `name` from the default walk (t_start 0.5 s), the plan
    taken `lead` samples after the step's start (0: aligned; 1: as under Gauss-Seidel)."""
    planner = GaitPlanner(t_start=0.5)
    inputs = []
    for k in range(STEPS):
        out = planner.outputs((k + lead) * T)
        step = dict(zip(PREVIEW, out["zmp_preview"], strict=True))
        step["preview_time"] = out["plan_time"]
        if name == "MpcConstrained":
            step |= dict(zip(SUPPORT_MIN, out["support_min_preview"], strict=True))
            step |= dict(zip(SUPPORT_MAX, out["support_max_preview"], strict=True))
        if name == "PreviewControl":
            step["zmp_ref"] = out["zmp_ref"]
        inputs.append(step)
    return inputs


@pytest.mark.parametrize("name", ["Mpc", "MpcConstrained", "PreviewControl"])
def test_a_preview_one_sample_ahead_is_shifted_back(name: str) -> None:
    """A plan one sample ahead with its preview_time gives what the aligned plan gives (the
    first step's row 1 aside, which the walk's rest makes equal), C and reference alike.

    To 1e-9, not bit for bit: the planner evaluates the same instant as (k + 1)·T + (j − 1)·T
    and as k·T + j·T, which differ in the last bit."""
    results = {}
    for lead in (0, 1):
        with FmuInstance(fmu_file(name)) as fmu:
            fmu.initialize({})
            results["c", lead] = step_through(fmu, feed(name, lead), GENERATOR_OUTPUTS)
            assert not fmu.errors(), fmu.errors()
        results["py", lead] = step_through(REFERENCES[name](), feed(name, lead),
                                           GENERATOR_OUTPUTS)
    for out in GENERATOR_OUTPUTS:
        for kind in ("c", "py"):
            np.testing.assert_allclose(results[kind, 1][out], results[kind, 0][out],
                                       rtol=1e-9, atol=1e-9, err_msg=f"{kind} {out}")
        np.testing.assert_allclose(results["c", 1][out], results["py", 1][out], rtol=1e-9,
                                   atol=1e-9, err_msg=out)
    # and the shift matters: unshifted, the lead changes the trajectory
    assert np.max(np.abs(results["c", 1]["com_x"])) > 0.01


def test_a_preview_two_samples_ahead_is_refused() -> None:
    with FmuInstance(fmu_file("Mpc")) as fmu:
        fmu.initialize({})
        fmu.set({"preview_time": 2 * T})
        with pytest.raises(FMICallException):
            fmu.do_step(T)
        assert any("preview_time" in e for e in fmu.errors()), fmu.errors()


def best_lag(model: np.ndarray, ref: np.ndarray, lags: range) -> int:
    """The shift (samples) of model against ref with the least RMS difference; positive:
    the model leads (model[k] fits ref[k + lag])."""
    n = len(ref)
    rms = {lag: float(np.sqrt(np.mean((model[10:n - 10] - ref[10 + lag:n - 10 + lag]) ** 2)))
           for lag in lags}
    return min(rms, key=rms.get)


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_fig5_model_zmp_fits_the_reference_best_at_lag_0(master: str) -> None:
    data = orchestrator.run(ROOT / "ssp" / "walk_mpc.ssd", stop_time=7.0, master=master,
                            parameter_sets=[ROOT / "ssp" / "parameters" / "walk.ssv"]).data
    assert best_lag(data["com.zmp"], data["gait.zmp_ref"], range(-3, 4)) == 0
