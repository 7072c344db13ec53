"""Cost of the co-simulation against direct calls, one table per run.

    python -m benchmarks.bench_orchestrator [--seconds 10]

1. The full closed loop walking (fmus/walk_mpc.ssp, 10 s) through the orchestrator, against
   the same blocks stepped in one Python loop through direct calls of the Python reference
   classes and the plant class (the "monolithic" loop). Target: co-simulation ≤ 1.3× direct.
2. Real-time factor of the full co-simulation (simulated s per wall s). Target ≥ 40×.
3. The orchestrator's own per-step cost, from a run with trivial FMUs (Push and four
   pass-through AngularMomentum blocks in a chain), against a hand-written loop making the
   same FMI calls.
"""

from __future__ import annotations

import argparse
import ctypes
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import orchestrator
from benchmarks.monolithic import run_direct
from orchestrator.instance import FmuInstance

ROOT = Path(__file__).resolve().parents[1]
FMUS = ROOT / "fmus"


def trivial_system(folder: Path, n_am: int = 4) -> Path:
    """push and am1 → am2 → … → amN chained on com_x (Push's force, in N, cannot drive a
    position input)."""
    comps = "\n".join([f'<ssd:Component name="push" source="{FMUS / "Push.fmu"}"/>'] + [
        f'<ssd:Component name="am{i}" source="{FMUS / "AngularMomentum.fmu"}"/>'
        for i in range(1, n_am + 1)])
    wires = "\n".join(
        f'<ssd:Connection startElement="am{i}" startConnector="com_x_cmd" '
        f'endElement="am{i + 1}" endConnector="com_x_in"/>' for i in range(1, n_am))
    path = folder / "trivial.ssd"
    path.write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
 version="1.0" name="trivial"><ssd:System name="root"><ssd:Elements>{comps}</ssd:Elements>
<ssd:Connections>{wires}</ssd:Connections></ssd:System></ssd:SystemStructureDescription>""")
    return path


def hand_loop(n_am: int, steps: int) -> float:
    """The same FMI calls as the orchestrator makes on the trivial system, written by hand:
    per AM block one setReal of its wired input, doStep, getReal of its 4 outputs; each FMI
    function called as the orchestrator calls it (FMPy's loaded C function, no Python wrapper)
    and its status checked."""
    push = FmuInstance(FMUS / "Push.fmu", "push")
    ams = [FmuInstance(FMUS / "AngularMomentum.fmu", f"am{i}") for i in range(n_am)]
    try:
        for f in [push, *ams]:
            f.initialize({"enabled": False} if f is not push else None)
        out_vr = (ctypes.c_uint * 4)(*[ams[0].variables[n].valueReference for n in
                                      ("com_x_cmd", "com_vx_cmd", "com_ax_cmd", "x_am")])
        in_vr = (ctypes.c_uint * 1)(ams[0].variables["com_x_in"].valueReference)
        pf = (ctypes.c_uint * 1)(push.variables["push_force"].valueReference)
        buf_out = (ctypes.c_double * 4)()
        buf_in = (ctypes.c_double * 1)()
        buf_p = (ctypes.c_double * 1)()
        p_dll, p = push.fmu.dll, push.fmu.component
        blocks = [(am.fmu.dll.fmi2SetReal, am.fmu.dll.fmi2DoStep, am.fmu.dll.fmi2GetReal,
                   am.fmu.component) for am in ams]
        t0 = time.perf_counter()
        for k in range(steps):
            t = k * 0.01
            if p_dll.fmi2DoStep(p, t, 0.01, 1) or p_dll.fmi2GetReal(p, pf, 1, buf_p):
                raise RuntimeError("push failed")
            for j, (set_real, do_step, get_real, c) in enumerate(blocks):
                if j and set_real(c, in_vr, 1, buf_in):
                    raise RuntimeError("setReal failed")
                if do_step(c, t, 0.01, 1) or get_real(c, out_vr, 4, buf_out):
                    raise RuntimeError("am failed")
                buf_in[0] = buf_out[0]
        return (time.perf_counter() - t0) / steps
    finally:
        for f in [push, *ams]:
            f.close()


def best_of(n: int, fn: Callable[[], float]) -> float:
    return min(fn() for _ in range(n))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    steps = round(args.seconds / 0.01)
    rows = []
    walk = FMUS / "walk_mpc.ssp"
    if walk.exists():
        walk_set = [ROOT / "ssp" / "parameters" / "walk.ssv"]
        runs, calls = [], []
        for _ in range(5):
            t0 = time.perf_counter()
            runs.append(orchestrator.run(walk, stop_time=args.seconds, parameter_sets=walk_set))
            calls.append(time.perf_counter() - t0)
        assert all(r.completed for r in runs)
        call = min(calls)
        whole = min(r.metadata["wall_time_s"] for r in runs)
        loop = min(r.metadata["stepping_wall_time_s"] for r in runs)
        direct = best_of(5, lambda: _timed(lambda: run_direct(args.seconds)))
        rows += [("closed loop, the orchestrator.run call: read the .ssp, load, run, free (s)",
                  call),
                 ("real-time factor of that call (issue 20's target >= 150)", args.seconds / call),
                 ("closed loop, orchestrator, whole run incl. loading (s)", whole),
                 ("closed loop, orchestrator, stepping only (s)", loop),
                 ("closed loop, direct Python loop (s)", direct),
                 ("ratio co-simulation (whole run) / direct (target <= 1.3)", whole / direct),
                 ("ratio co-simulation (stepping) / direct", loop / direct),
                 ("real-time factor, whole run (target >= 40)", args.seconds / whole),
                 ("real-time factor, stepping only", args.seconds / loop)]
    with tempfile.TemporaryDirectory() as tmp:
        ssd = trivial_system(Path(tmp))
        sets = {f"am{i}.enabled": False for i in range(1, 5)}

        orchs, hands = [], []
        for _ in range(7):  # in turn, so that both meet the shared machine in the same state
            run = orchestrator.run(ssd, stop_time=args.seconds, set=sets)
            orchs.append(run.metadata["stepping_wall_time_s"] / steps)
            hands.append(hand_loop(4, steps))
        orch, hand = min(orchs), min(hands)
    rows += [("trivial system, orchestrator per step (us)", 1e6 * orch),
             ("trivial system, hand-written FMI loop per step (us)", 1e6 * hand),
             ("orchestrator's own cost per step (us)", 1e6 * (orch - hand)),
             ("  per component and step (us)", 1e6 * (orch - hand) / 5)]
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:{width}s}  {value:10.3f}")


def _timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    np.seterr(all="raise")
    main()
