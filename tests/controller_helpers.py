"""Run the C controller FMUs and their Python references on the same input sequences."""

from __future__ import annotations

import numpy as np

from controller_fmu.gait_planner import GaitPlanner
from orchestrator.instance import FmuInstance
from tests.conftest import fmu_file

T = 0.01
PREVIEW = [f"zmp_preview[{j}]" for j in range(1, 101)]


def walking_previews(n: int, **plan: float) -> tuple[np.ndarray, np.ndarray]:
    """(zmp_ref (n,), zmp_preview (n, 100)) of the default walk, sampled every T from t = 0."""
    planner = GaitPlanner(**plan)
    refs, previews = [], []
    for k in range(n):
        out = planner.outputs(k * T)
        refs.append(out["zmp_ref"])
        previews.append(out["zmp_preview"])
    return np.array(refs), np.array(previews)


def run_com_generator(name: str, parameters: dict, zmp_ref: np.ndarray, previews: np.ndarray,
                      measured: np.ndarray | None = None,
                      zmp_meas: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Step the Mpc or PreviewControl FMU over the sequences; outputs after each step."""
    names = ["com_x", "com_vx", "com_ax", "com_jerk", "zmp"]
    rows = []
    with FmuInstance(fmu_file(name)) as fmu:
        fmu.initialize(parameters)
        for k in range(len(previews)):
            inputs = dict(zip(PREVIEW, previews[k], strict=True))
            if name == "PreviewControl":
                inputs["zmp_ref"] = zmp_ref[k]
                if zmp_meas is not None:
                    inputs["zmp_meas"] = zmp_meas[k]
            if measured is not None:
                inputs.update(com_x_meas=measured[k, 0], com_vx_meas=measured[k, 1],
                              com_ax_meas=measured[k, 2])
            fmu.set(inputs)
            fmu.do_step(T)
            rows.append([fmu.get(n) for n in names])
        assert not fmu.errors(), fmu.errors()
    data = np.array(rows)
    return {n: data[:, i] for i, n in enumerate(names)}


SUPPORT_MIN = [f"support_min_preview[{j}]" for j in range(1, 101)]
SUPPORT_MAX = [f"support_max_preview[{j}]" for j in range(1, 101)]
CONSTRAINED_OUTPUTS = ("com_x", "com_vx", "com_ax", "com_jerk", "zmp", "active_constraints",
                       "qp_status", "qp_iterations")


def plan_previews(n: int, **plan: float) -> dict[str, np.ndarray]:
    """zmp_preview, support_min_preview, support_max_preview (n, 100) of a plan, every T."""
    planner = GaitPlanner(**plan)
    outs = [planner.outputs(k * T) for k in range(n)]
    return {key: np.array([o[key] for o in outs])
            for key in ("zmp_preview", "support_min_preview", "support_max_preview")}


def run_constrained(parameters: dict, previews: dict[str, np.ndarray],
                    measured: np.ndarray | None = None,
                    fmu: FmuInstance | None = None) -> dict:
    """Step the MpcConstrained FMU over the previews (and measured states): each output after
    each step, and the warnings logged. Pass an initialized fmu to continue it instead."""
    def steps(f: FmuInstance) -> dict[str, np.ndarray]:
        rows = []
        for k in range(len(previews["zmp_preview"])):
            inputs = dict(zip(PREVIEW, previews["zmp_preview"][k], strict=True))
            inputs |= dict(zip(SUPPORT_MIN, previews["support_min_preview"][k], strict=True))
            inputs |= dict(zip(SUPPORT_MAX, previews["support_max_preview"][k], strict=True))
            if measured is not None:
                inputs.update(com_x_meas=measured[k, 0], com_vx_meas=measured[k, 1],
                              com_ax_meas=measured[k, 2])
            f.set(inputs)
            f.do_step(T)
            rows.append([f.get(n) for n in CONSTRAINED_OUTPUTS])
        data = np.array(rows)
        return {n: data[:, i] for i, n in enumerate(CONSTRAINED_OUTPUTS)}

    if fmu is not None:
        return steps(fmu)
    with FmuInstance(fmu_file("MpcConstrained")) as f:
        f.initialize(parameters)
        out = steps(f)
        assert not f.errors(), f.errors()
        out["warnings"] = [m.text for m in f.log if m.status == "Warning"]
        return out
