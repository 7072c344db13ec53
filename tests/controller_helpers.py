"""Run the C controller FMUs and their Python references on the same input sequences.

One harness drives both: an FmuInstance and a reference (controller_fmu.reference) take the
same calls (set, do_step, get_many) on the same FMI names.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from controller_fmu import AngularMomentum, Mpc, MpcConstrained, PreviewControl, Stabilizer
from controller_fmu.gait_planner import GaitPlanner
from controller_fmu.reference import Reference
from controller_fmu.spec import preview_names
from orchestrator.instance import FmuInstance
from tests.paths import fmu_file

T = 0.01
PREVIEW = preview_names("zmp_preview")


def walking_previews(n: int, **plan: float) -> tuple[np.ndarray, np.ndarray]:
    """(zmp_ref (n,), zmp_preview (n, PREVIEW_LENGTH)) of the default walk, every T from 0."""
    planner = GaitPlanner(**plan)
    refs, previews = [], []
    for k in range(n):
        out = planner.outputs(k * T)
        refs.append(out["zmp_ref"])
        previews.append(out["zmp_preview"])
    return np.array(refs), np.array(previews)


REFERENCES: dict[str, type[Reference]] = {
    "Mpc": Mpc, "MpcConstrained": MpcConstrained, "PreviewControl": PreviewControl,
    "AngularMomentum": AngularMomentum, "Stabilizer": Stabilizer}
"""The stateful blocks' references, by block name."""


def step_through(block: FmuInstance | Reference, inputs: list[dict],
                 names: tuple[str, ...] | list[str], measured: np.ndarray | None = None,
                 pivoting: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Set each step's inputs (and the measured CoM state and pivoting, if given) and step
    T; the named outputs after each step. block: an initialized FMU or a reference."""
    rows = []
    for k, step_inputs in enumerate(inputs):
        if measured is not None:
            step_inputs = step_inputs | {"com_x_meas": measured[k, 0],
                                         "com_vx_meas": measured[k, 1],
                                         "com_ax_meas": measured[k, 2]}
        if pivoting is not None:
            step_inputs = step_inputs | {"pivoting": bool(pivoting[k])}
        block.set(step_inputs)
        block.do_step(T)
        out = block.get_many(names)
        rows.append([out[n] for n in names])
    data = np.array(rows)
    return {n: data[:, i] for i, n in enumerate(names)}


def run_block(name: str, parameters: Mapping, inputs: list[dict],
              names: tuple[str, ...] | list[str], reference: bool = False,
              measured: np.ndarray | None = None,
              pivoting: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """step_through the FMU fmus/NAME.fmu, initialized with the parameters, or (reference)
    its numpy reference constructed with the same parameters."""
    if reference:
        return step_through(REFERENCES[name](**parameters), inputs, names, measured, pivoting)
    with FmuInstance(fmu_file(name)) as fmu:
        fmu.initialize(dict(parameters))
        out = step_through(fmu, inputs, names, measured, pivoting)
        assert not fmu.errors(), fmu.errors()
    return out


GENERATOR_OUTPUTS = ["com_x", "com_vx", "com_ax", "com_jerk", "zmp", "disturbance_acc"]


def measured_walk(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A random-walk measured CoM state (n, 3) and a pivoting pattern (n,) with two spells."""
    rng = np.random.default_rng(seed)
    measured = np.cumsum(rng.normal(size=(n, 3)) * [1e-4, 1e-3, 1e-2], axis=0)
    pivoting = np.zeros(n, dtype=bool)
    pivoting[n // 5: n // 5 + 7] = pivoting[n // 2: n // 2 + 20] = True
    return measured, pivoting


def run_com_generator(name: str, parameters: dict, zmp_ref: np.ndarray, previews: np.ndarray,
                      measured: np.ndarray | None = None,
                      zmp_meas: np.ndarray | None = None,
                      pivoting: np.ndarray | None = None,
                      reference: bool = False) -> dict[str, np.ndarray]:
    """Step the Mpc or PreviewControl FMU (or its reference) over the sequences; the
    outputs after each step."""
    inputs = []
    for k in range(len(previews)):
        step_inputs = dict(zip(PREVIEW, previews[k], strict=True))
        if name == "PreviewControl":
            step_inputs["zmp_ref"] = zmp_ref[k]
            if zmp_meas is not None:
                step_inputs["zmp_meas"] = zmp_meas[k]
        inputs.append(step_inputs)
    return run_block(name, parameters, inputs, GENERATOR_OUTPUTS, reference, measured,
                     pivoting)


SUPPORT_MIN = preview_names("support_min_preview")
SUPPORT_MAX = preview_names("support_max_preview")
CONSTRAINED_OUTPUTS = ("com_x", "com_vx", "com_ax", "com_jerk", "zmp", "active_constraints",
                       "qp_status", "qp_iterations", "disturbance_acc")


def anchored_against_reference(name: str, params: dict, seed: int
                               ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """Run CoM generator `name` with feedback = anchored over 300 steps of a walk's previews
    and a measured walk (measured_walk(300, seed)), as its C FMU and as its reference, and
    hold the C to the reference to 1e-9. Returns the C outputs, the measured (x, ẋ, ẍ) and
    the pivoting flags."""
    zmp_ref, previews = walking_previews(300)
    measured, pivoting = measured_walk(300, seed)
    c, py = (run_com_generator(name, params | {"feedback": 2}, zmp_ref, previews,
                               measured=measured, pivoting=pivoting, reference=reference)
             for reference in (False, True))
    for out in GENERATOR_OUTPUTS:
        np.testing.assert_allclose(c[out], py[out], rtol=1e-9, atol=1e-9, err_msg=out)
    return c, measured, pivoting


def plan_previews(n: int, **plan: float) -> dict[str, np.ndarray]:
    """zmp_preview, support_min_preview, support_max_preview (n, PREVIEW_LENGTH), every T."""
    planner = GaitPlanner(**plan)
    outs = [planner.outputs(k * T) for k in range(n)]
    return {key: np.array([o[key] for o in outs])
            for key in ("zmp_preview", "support_min_preview", "support_max_preview")}


def constrained_inputs(previews: dict[str, np.ndarray]) -> list[dict]:
    """Each step's inputs of MpcConstrained from the three previews (n, PREVIEW_LENGTH)."""
    return [dict(zip(PREVIEW, previews["zmp_preview"][k], strict=True))
            | dict(zip(SUPPORT_MIN, previews["support_min_preview"][k], strict=True))
            | dict(zip(SUPPORT_MAX, previews["support_max_preview"][k], strict=True))
            for k in range(len(previews["zmp_preview"]))]


def run_constrained(parameters: dict, previews: dict[str, np.ndarray],
                    measured: np.ndarray | None = None,
                    fmu: FmuInstance | None = None,
                    pivoting: np.ndarray | None = None) -> dict:
    """Step the MpcConstrained FMU over the previews (and measured states): each output after
    each step, and the warnings logged. Pass an initialized fmu to continue it instead."""
    inputs = constrained_inputs(previews)
    if fmu is not None:
        return step_through(fmu, inputs, CONSTRAINED_OUTPUTS, measured, pivoting)
    with FmuInstance(fmu_file("MpcConstrained")) as f:
        f.initialize(parameters)
        out = step_through(f, inputs, CONSTRAINED_OUTPUTS, measured, pivoting)
        assert not f.errors(), f.errors()
        out["warnings"] = [m.text for m in f.log if m.status == "Warning"]
        return out


def anchored_start(c: dict[str, np.ndarray], measured: np.ndarray, gain: float,
                   T: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """What an anchored generator's command (com_x, com_vx) must be at each step, from its
    own outputs alone: the model state predicted from the last command s and jerk u
    (x + T·v + T²/2·a_c + T³/6·u, v + T·a_c + T²/2·u with a_c = com_ax − u·T/2, from rest at
    the first step), moved toward the measured x, v by gain."""
    x0 = np.concatenate([[0.0], c["com_x"][:-1]])
    v0 = np.concatenate([[0.0], c["com_vx"][:-1]])
    u = np.concatenate([[0.0], c["com_jerk"][:-1]])
    a = np.concatenate([[0.0], c["com_ax"][:-1]]) - u * T / 2
    x = x0 + T * v0 + T * T / 2 * a + T**3 / 6 * u
    v = v0 + T * a + T * T / 2 * u
    return (1 - gain) * x + gain * measured[:, 0], (1 - gain) * v + gain * measured[:, 1]
