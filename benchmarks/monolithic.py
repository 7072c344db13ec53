"""The walking closed loop without co-simulation: the Python reference classes and the plant
class stepped in one Python loop, in the Gauss-Seidel order the orchestrator uses
(gait, push, com, am, plant; the plant's sensors fed back one step late)."""

from __future__ import annotations

import numpy as np

from controller_fmu import AngularMomentum, GaitPlanner, Mpc, Push
from plant_fmu.model import NaoSagittal

T = 0.01


def plant_inputs(cmd: dict, plan: dict, force: float) -> dict:
    """The plant's inputs from AngularMomentum's commands, the GaitPlanner outputs and the push
    force (N), as the SSP systems wire them."""
    return {"com_x_cmd": cmd["com_x_cmd"], "com_vx_cmd": cmd["com_vx_cmd"],
            "com_ax_cmd": cmd["com_ax_cmd"], "left_foot_x": plan["left_foot_x"],
            "left_foot_z": plan["left_foot_z"], "right_foot_x": plan["right_foot_x"],
            "right_foot_z": plan["right_foot_z"], "stance": int(plan["stance"]),
            "push_force": force}


def run_direct(seconds: float) -> list[float]:
    """Walk the default plan for `seconds`; returns the plant's com_x at each step (m)."""
    gait, push, mpc, am = GaitPlanner(), Push(force=0.0), Mpc(), AngularMomentum()
    plant = NaoSagittal()
    sensed = plant.outputs()
    com_x = []
    for k in range(round(seconds / T)):
        t = (k + 1) * T
        plan = gait.outputs(t)
        force = push.push_force(t)
        mpc.step(plan["zmp_preview"],
                 np.array([sensed["com_x"], sensed["com_vx"], sensed["com_ax"]]))
        m = mpc.outputs()
        cmd = am.outputs(sensed["theta"], sensed["theta_rate"], m["com_x"], m["com_vx"],
                         m["com_ax"])
        am.step(sensed["theta"], sensed["theta_rate"], T)
        plant.step(plant_inputs(cmd, plan, force), T)
        sensed = plant.outputs()
        com_x.append(sensed["com_x"])
    return com_x
