"""Standalone run of the controller FMUs: the default walk through GaitPlanner → Mpc and
GaitPlanner → PreviewControl, each followed by AngularMomentum, with Push beside them.

    python -m controller_fmu.demo [--fmus fmus] [--out out/demo] [--stop-time 7]

No plant is in the loop (θ = 0), so this shows the CoM generators on their own models.
Writes results.csv, summary.json and walk.png to --out and prints the summary.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from orchestrator.instance import FmuInstance

T = 0.01
PREVIEW = [f"zmp_preview[{j}]" for j in range(1, 101)]
COLUMNS = ["time", "zmp_ref", "support_min_x", "support_max_x", "push_force",
           "mpc_com_x", "mpc_zmp", "mpc_com_jerk", "pc_com_x", "pc_zmp", "pc_com_jerk",
           "am_com_x_cmd"]


def run(fmu_dir: Path, stop_time: float) -> np.ndarray:
    """Step the blocks for stop_time seconds; one row of COLUMNS per communication point."""
    names = ["GaitPlanner", "Mpc", "PreviewControl", "AngularMomentum", "Push"]
    blocks = {n: FmuInstance(fmu_dir / f"{n}.fmu", n) for n in names}
    rows = []
    try:
        for b in blocks.values():
            b.initialize()
        gp, mpc, pc, am, push = (blocks[n] for n in names)
        for k in range(round(stop_time / T) + 1):
            plan = gp.get_many(["zmp_ref", "support_min_x", "support_max_x", *PREVIEW])
            preview = {n: plan[n] for n in PREVIEW}
            mpc_out = mpc.get_many(["com_x", "com_vx", "com_ax", "zmp", "com_jerk"])
            am.set({"com_x_in": mpc_out["com_x"], "com_vx_in": mpc_out["com_vx"],
                    "com_ax_in": mpc_out["com_ax"], "theta": 0.0, "theta_rate": 0.0})
            pc_out = pc.get_many(["com_x", "zmp", "com_jerk"])
            rows.append([k * T, plan["zmp_ref"], plan["support_min_x"], plan["support_max_x"],
                         push.get("push_force"), mpc_out["com_x"], mpc_out["zmp"],
                         mpc_out["com_jerk"], pc_out["com_x"], pc_out["zmp"],
                         pc_out["com_jerk"], am.get("com_x_cmd")])
            if k * T >= stop_time - 1e-9:
                break
            mpc.set(preview)
            pc.set({**preview, "zmp_ref": plan["zmp_ref"]})
            for b in blocks.values():
                b.do_step(T)
    finally:
        for b in blocks.values():
            b.close()
    return np.array(rows)


def summarize(data: np.ndarray) -> dict[str, float | bool]:
    """ZMP tracking of each CoM generator against the plan (m, m/s³)."""
    col = {n: data[:, i] for i, n in enumerate(COLUMNS)}
    out: dict[str, float | bool] = {}
    for key, label in (("mpc", "Mpc"), ("pc", "PreviewControl")):
        err = col[f"{key}_zmp"] - col["zmp_ref"]
        out[f"{label}.zmp_rms_error_m"] = float(np.sqrt(np.mean(err**2)))
        out[f"{label}.zmp_max_error_m"] = float(np.max(np.abs(err)))
        out[f"{label}.jerk_rms_m_s3"] = float(np.sqrt(np.mean(col[f"{key}_com_jerk"] ** 2)))
        zmp = col[f"{key}_zmp"]
        inside = (zmp >= col["support_min_x"]) & (zmp <= col["support_max_x"])
        out[f"{label}.zmp_inside_support"] = bool(np.all(inside))
    out["AngularMomentum.pass_through_exact"] = bool(np.array_equal(col["am_com_x_cmd"],
                                                                    col["mpc_com_x"]))
    out["Push.impulse_n_s"] = float(col["push_force"].sum() * T)
    return out


def plot(data: np.ndarray, path: Path) -> None:
    """ZMP reference, support polygon and both generators' model ZMP and CoM over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    col = {n: data[:, i] for i, n in enumerate(COLUMNS)}
    fig, (ax, aj) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    ax.fill_between(col["time"], col["support_min_x"], col["support_max_x"], color="0.9",
                    label="support polygon")
    ax.plot(col["time"], col["zmp_ref"], "k--", label="ZMP reference")
    ax.plot(col["time"], col["mpc_zmp"], label="Mpc model ZMP")
    ax.plot(col["time"], col["mpc_com_x"], label="Mpc CoM")
    ax.plot(col["time"], col["pc_zmp"], ":", label="PreviewControl model ZMP")
    ax.set_ylabel("x (m)")
    ax.legend(loc="upper left", fontsize=8)
    aj.plot(col["time"], col["mpc_com_jerk"], label="Mpc")
    aj.plot(col["time"], col["pc_com_jerk"], ":", label="PreviewControl")
    aj.set_ylabel("jerk (m/s³)")
    aj.set_xlabel("time (s)")
    aj.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", type=Path, default=Path("fmus"))
    parser.add_argument("--out", type=Path, default=Path("out/demo"))
    parser.add_argument("--stop-time", type=float, default=7.0)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    data = run(args.fmus, args.stop_time)
    with open(args.out / "results.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        writer.writerows(data.tolist())
    summary = summarize(data)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot(data, args.out / "walk.png")
    for key, value in summary.items():
        print(f"{key:40s} {value}")
    print(f"wrote {args.out}/results.csv, summary.json, walk.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
