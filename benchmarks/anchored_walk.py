"""The Fig. 5 walk with the CoM generators in feedback = anchored, and variants, in one Python
loop.

    .venv/bin/python -m benchmarks.anchored_walk

The loop is monolithic.py's (gait, com, am, plant; the plant's sensors one step late) on the
walk of ssp/parameters/walk.ssv, 7 s. Rows, per generator (Mpc, PreviewControl):
- off: the paper's open loop;
- anchored: as the FMUs and the walk_* systems run it (com_x_meas = the plant's com_x_servo,
  the defaults feedback_gain = 0.2 and, PreviewControl, disturbance_decay = 0);
- anchored, feedback_gain 1: the measured x, ẋ taken whole (the first formulation);
- anchored, world frame: com_x_meas = the plant's com_x instead of com_x_servo;
- anchored, no d: the disturbance estimate left out of the prediction (gain_disturbance 0);
- PreviewControl, disturbance_decay 1: d held over the whole preview.
Columns: ZMP error RMS (the generator's zmp against zmp_ref, m), the plant's CoP against
zmp_ref RMS (m), steps the plant spent pivoting, fallen, RMS of d (m/s²).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks.monolithic import am_command, plant_inputs
from controller_fmu import AngularMomentum, GaitPlanner, Mpc, PreviewControl
from plant_fmu.model import NaoSagittal

T = 0.01
WALK = {"n_steps": 8, "step_length": 0.04, "step_time": 0.5, "double_support_time": 0.1,
        "t_start": 1.0}


def walk(block: type, world_frame: bool = False, disturbance: bool = True,
         seconds: float = 7.0, **params: Any) -> dict[str, float]:
    """One walk of generator class block with params; the figures of the module docstring."""
    gait, com, am, plant = GaitPlanner(**WALK), block(**params), AngularMomentum(), \
        NaoSagittal()
    if not disturbance:
        com.gain_disturbance = 0.0
    sensed = plant.outputs()
    zmp_err, cop_err, dist = [], [], []
    pivoting, fallen = 0, False
    for k in range(round(seconds / T)):
        t = (k + 1) * T
        plan = gait.outputs(t)
        inputs = {"zmp_preview": plan["zmp_preview"], "preview_time": plan["plan_time"],
                  "com_x_meas": sensed["com_x" if world_frame else "com_x_servo"],
                  "com_vx_meas": sensed["com_vx"], "com_ax_meas": sensed["com_ax"],
                  "pivoting": bool(sensed["pivoting"])}
        if block is PreviewControl:
            inputs["zmp_ref"] = plan["zmp_ref"]
        m = com.step(inputs)
        cmd = am_command(am, sensed, m)
        plant.step(plant_inputs(cmd, plan, 0.0), T)
        sensed = plant.outputs()
        pivoting += bool(sensed["pivoting"])
        fallen |= bool(sensed["fallen"])
        zmp_err.append(m["zmp"] - plan["zmp_ref"])
        cop_err.append(sensed["cop_x"] - plan["zmp_ref"])
        dist.append(com.disturbance_acc)
    rms = lambda v: float(np.sqrt(np.mean(np.square(v))))  # noqa: E731
    return {"zmp_rms_m": rms(zmp_err), "cop_rms_m": rms(cop_err), "pivoting_steps": pivoting,
            "fallen": fallen, "d_rms_m_s2": rms(dist)}


def main() -> None:
    """Print the table."""
    rows = {}
    for name, block in (("Mpc", Mpc), ("PreviewControl", PreviewControl)):
        rows[f"{name}, off"] = walk(block)
        rows[f"{name}, anchored"] = walk(block, feedback="anchored")
        rows[f"{name}, anchored, feedback_gain 1"] = walk(block, feedback="anchored",
                                                         feedback_gain=1.0)
        rows[f"{name}, anchored, world frame"] = walk(block, world_frame=True,
                                                     feedback="anchored")
        rows[f"{name}, anchored, no d"] = walk(block, disturbance=False, feedback="anchored")
    rows["PreviewControl, anchored, disturbance_decay 1"] = walk(
        PreviewControl, feedback="anchored", disturbance_decay=1.0)
    print("| run | ZMP err RMS mm | CoP − ref RMS mm | pivoting steps | fallen | d RMS m/s² |")
    print("|---|--:|--:|--:|---|--:|")
    for name, r in rows.items():
        zmp = 1e3 * r["zmp_rms_m"]
        zmp_text = f"{zmp:.2f}" if zmp < 1e3 else "diverges"
        cop = 1e3 * r["cop_rms_m"]
        cop_text = f"{cop:.2f}" if cop < 1e3 else "diverges"
        d_text = f"{r['d_rms_m_s2']:.3f}" if r["d_rms_m_s2"] < 1e3 else "diverges"
        print(f"| {name} | {zmp_text} | {cop_text} | {r['pivoting_steps']} | {r['fallen']} | "
              f"{d_text} |")


if __name__ == "__main__":
    main()
