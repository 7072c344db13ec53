"""The walking closed loop without co-simulation: the Python reference classes and the plant
class stepped in one Python loop, in the Gauss-Seidel order the orchestrator uses
(gait, push, com, am, plant; the plant's sensors fed back one step late)."""

from __future__ import annotations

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


def am_command(am: AngularMomentum, sensed: dict, generator: dict) -> dict:
    """AngularMomentum's commands from the plant's sensed theta, theta_rate and the CoM
    generator's com_x, com_vx, com_ax (its feedthrough); then its step over T."""
    am.set({"theta": sensed["theta"], "theta_rate": sensed["theta_rate"],
            "com_x_in": generator["com_x"], "com_vx_in": generator["com_vx"],
            "com_ax_in": generator["com_ax"]})
    cmd = am.outputs()
    am.do_step(T)
    return cmd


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
        m = mpc.step({"zmp_preview": plan["zmp_preview"], "preview_time": plan["plan_time"],
                      "com_x_meas": sensed["com_x"],
                      "com_vx_meas": sensed["com_vx"], "com_ax_meas": sensed["com_ax"]})
        cmd = am_command(am, sensed, m)
        plant.step(plant_inputs(cmd, plan, force), T)
        sensed = plant.outputs()
        com_x.append(sensed["com_x"])
    return com_x
