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
