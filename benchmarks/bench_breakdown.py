"""Where a 10 ms step of the closed-loop walk goes: a per-step cost breakdown.

    python -m benchmarks.bench_breakdown [--seconds 10] [--repeat 3]

1. fmus/walk_mpc.ssp with walk.ssv runs through the orchestrator, plain (the stepping time),
   then once with each FMI call of each component timed (perf_counter around the Master's
   bound FMI functions: set inputs, doStep, get outputs), and its recording (`_row`) timed;
   the plant's inputs of every step are kept.
2. Those inputs are replayed into the plant three ways: the plain
   NaoSagittal class with pymunk's cpSpaceStep timed (its substeps), the Python Adapter over
   plain memoryviews (what the C binary calls), and the built FMU through the same ctypes
   calls as the orchestrator. Differences split the plant into physics (pymunk), servo and
   sensor Python (model.step less pymunk), the adapter, and the C glue with its ctypes call.
3. The orchestrator's own bookkeeping is the plain stepping time less every component's
   calls and the recording.
Each timer costs about 0.1 us (measured and subtracted). Each of --repeat repetitions takes
every measurement once, in turn (the machine's speed drifts); each figure is its best.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

import orchestrator
from orchestrator import master as master_mod
from orchestrator.system import load_system
from plant_fmu import fmu as plant_adapter
from plant_fmu import model as plant_model
from plant_fmu.model import NaoParams, NaoSagittal, PlantInputs

ROOT = Path(__file__).resolve().parents[1]
WALK = ROOT / "fmus" / "walk_mpc.ssp"
WALK_SET = [ROOT / "ssp" / "parameters" / "walk.ssv"]
clock = time.perf_counter


def timer_cost(n: int = 100_000) -> float:
    """Cost (s) of one clock() pair."""
    t0 = clock()
    for _ in range(n):
        clock()
    return (clock() - t0) / n


def instrumented_run(seconds: float) -> tuple[dict[str, float], dict[str, int], float,
                                               list[dict], dict]:
    """One orchestrated run with every FMI call of every component timed: ({component: s},
    {component: calls timed}, recording s, the plant's inputs per step, the plant's
    parameters). The Master's bound FMI functions are wrapped after `open`."""
    spent: dict[str, float] = {}
    calls: dict[str, int] = {}
    record = [0.0]
    plant_inputs: list[dict] = []
    M = master_mod.Master
    orig_row = M._row

    def timed(name: str, fn: Any) -> Any:
        def call(*args: Any) -> int:
            t0 = clock()
            status = fn(*args)
            spent[name] += clock() - t0
            calls[name] += 1
            return status
        call.__name__ = getattr(fn, "__name__", "call")
        return call

    def row(self: Any, t: float) -> np.ndarray:
        t0 = clock()
        r = orig_row(self, t)
        record[0] += clock() - t0
        return r

    M._row = row
    try:
        with load_system(WALK, WALK_SET) as system:
            params = dict(system.components["plant"].parameters)
            m = M(system, 0.0, seconds, 0.01)
            m.open()
            try:
                for slot in m._slots:
                    spent[slot.name], calls[slot.name] = 0.0, 0
                    slot.moves_in = [(timed(slot.name, c), *rest) for c, *rest in slot.moves_in]
                    slot.moves_out = [(timed(slot.name, c), *rest)
                                      for c, *rest in slot.moves_out]
                    step = timed(slot.name, slot.do_step)
                    if slot.name == "plant":  # keep the inputs each doStep is made with
                        groups = list(slot.inputs.values())

                        def do_step(*args: Any, _step: Any = step, _groups: list = groups) -> int:
                            plant_inputs.append({p.name: v.item() for g in _groups
                                                 for p, v in zip(g.ports, g.view, strict=True)})
                            return _step(*args)
                        slot.do_step = do_step
                    else:
                        slot.do_step = step
                m.run()
            finally:
                m.close()
    finally:
        M._row = orig_row
    return spent, calls, record[0], plant_inputs, params


class _TimedLib:
    """pymunk's cffi lib with cpSpaceStep timed; every other function passes through (and
    is cached on the instance, so it costs what the module's lookup costs)."""

    def __init__(self, lib: Any) -> None:
        self._lib = lib
        self.spent = 0.0
        step = lib.cpSpaceStep

        def cpSpaceStep(space: Any, h: float) -> None:  # noqa: N802 - pymunk's name
            t0 = clock()
            step(space, h)
            self.spent += clock() - t0

        self.cpSpaceStep = cpSpaceStep

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._lib, name)
        setattr(self, name, value)
        return value


def plant_params(values: dict) -> tuple[NaoParams, float]:
    names = {f.name for f in fields(NaoParams)}
    return (NaoParams(**{k: v for k, v in values.items() if k in names}),
            float(values.get("com_x0", 0.0)))


def replay_class(inputs: list[dict], values: dict, timed: bool) -> tuple[float, float, int]:
    """(wall s of model.step + outputs over the run, of which cpSpaceStep s, substeps)."""
    params, com_x0 = plant_params(values)
    model = NaoSagittal(params, com_x0=com_x0)
    us = [PlantInputs(**u) for u in inputs]
    lib = plant_model._lib
    timed_lib = _TimedLib(lib) if timed else None
    if timed_lib:
        plant_model._lib = timed_lib
    try:
        t0 = clock()
        for u in us:
            model.step(u, 0.01)
            model.outputs()
        wall = clock() - t0
    finally:
        plant_model._lib = lib
    return wall, timed_lib.spent if timed_lib else 0.0, len(us) * params.substeps


def replay_adapter(inputs: list[dict], values: dict) -> float:
    """Wall s of Adapter.step over the run, the adapter over plain memoryviews."""
    spec = plant_adapter.spec()
    kinds = {v["name"]: v["type"] for v in spec["variable"]}
    real_names = [n for n, k in kinds.items() if k == "Real"]
    int_names = [n for n, k in kinds.items() if k in ("Integer", "Enumeration")]
    bool_names = [n for n, k in kinds.items() if k == "Boolean"]
    start = {v["name"]: v.get("start", 0) for v in spec["variable"]}
    start.update(values)
    reals = np.array([float(start.get(n, 0.0)) for n in real_names])
    ints = np.array([int(start.get(n, 0)) for n in int_names], dtype=np.int32)
    bools = np.array([int(bool(start.get(n, 0))) for n in bool_names], dtype=np.int32)
    a = plant_adapter.Adapter(memoryview(reals).cast("B"), memoryview(ints).cast("B"),
                              memoryview(bools).cast("B"), ",".join(real_names),
                              ",".join(int_names), ",".join(bool_names))
    assert a.initialize() == ""
    ri = {n: i for i, n in enumerate(real_names)}
    ii = {n: i for i, n in enumerate(int_names)}
    moves = [(reals, ri[n]) if n in ri else (ints, ii[n]) for n in inputs[0]]
    rows = [list(u.values()) for u in inputs]
    wall = 0.0
    t = 0.0
    for row in rows:
        for (arr, j), v in zip(moves, row, strict=True):
            arr[j] = v
        t0 = clock()
        a.step(t, 0.01)
        wall += clock() - t0
        t += 0.01
    a.close()
    return wall


def replay_fmu(inputs: list[dict], values: dict) -> float:
    """Wall s of the plant FMU's set inputs + doStep + get outputs over the run, with the
    orchestrator's own calls (FMPy's loaded functions, ctypes buffers)."""
    with load_system(WALK, WALK_SET) as system:
        m = master_mod.Master(system, 0.0, 0.01 * len(inputs), 0.01)
        m.open()
        try:
            m._initialize(m._slots, {})
            slot = next(s for s in m._slots if s.name == "plant")
            wired = [(g, [p.name for p in g.ports]) for g in slot.inputs.values()]
            t0 = clock()
            wall = 0.0
            t = 0.0
            for u in inputs:
                for g, names in wired:
                    for k, n in enumerate(names):
                        g.buffer[k] = u[n]
                t0 = clock()
                for call, vr, n, buffer, *_ in slot.moves_in:
                    call(slot.handle, vr, n, buffer)
                slot.do_step(slot.handle, t, 0.01, 1)
                for call, vr, n, buffer, *_ in slot.moves_out:
                    call(slot.handle, vr, n, buffer)
                wall += clock() - t0
                t += 0.01
        finally:
            m.close()
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--compare-plant", type=Path, metavar="OLD.fmu",
                        help="also time the closed loop with this plant FMU (same run)")
    args = parser.parse_args()
    steps = round(args.seconds / 0.01)
    tc = timer_cost()
    # Every measurement once per repetition, in turn, so that each repetition meets the machine
    # in one state (a shared machine's speed drifts over seconds); the best of each.
    whole, stepping, other, runs, replays = [], [], [], [], []
    inputs: list[dict] = []
    values: dict = {}
    for k in range(args.repeat):
        r = orchestrator.run(WALK, stop_time=args.seconds, parameter_sets=WALK_SET)
        whole.append(r.metadata["wall_time_s"])
        stepping.append(r.metadata["stepping_wall_time_s"])
        if args.compare_plant:
            other.append(orchestrator.run(WALK, stop_time=args.seconds, parameter_sets=WALK_SET,
                                          replace={"plant": args.compare_plant}).metadata)
        runs.append(instrumented_run(args.seconds))
        if k == 0:
            inputs, values = runs[0][3], runs[0][4]
        replays.append((replay_class(inputs, values, False)[0], replay_class(inputs, values, True),
                        replay_adapter(inputs, values), replay_fmu(inputs, values)))
    loop = min(stepping)
    comps = {n: min(r[0][n] for r in runs) for n in runs[0][0]}
    recording = min(r[2] for r in runs)
    # a timer per FMI call and per recorded row: subtract their cost
    comps = {n: v - runs[0][1][n] * tc for n, v in comps.items()}
    recording -= (steps + 1) * tc
    plain = min(r[0] for r in replays)
    substeps = replays[0][1][2]
    physics = min(r[1][1] for r in replays) - substeps * tc
    adapter = min(r[2] for r in replays) - steps * tc
    fmu = min(r[3] for r in replays) - steps * tc
    plant = comps.pop("plant")
    per = 1e6 / steps
    total = loop * per
    rows: list[tuple[str, float]] = [(f"controller {n}: its FMI calls (set, doStep, get)",
                                      v * per)
                                     for n, v in comps.items()]
    plant_rows = [("plant: physics (pymunk cpSpaceStep)", physics * per),
                  ("plant: servo, ankle and sensor Python (model.step less pymunk)",
                   (plain - physics) * per),
                  ("plant: adapter (Adapter.step less model.step)", (adapter - plain) * per),
                  ("plant: C glue and the ctypes calls (FMU less Adapter.step)",
                   (fmu - adapter) * per)]
    rows += plant_rows
    rows.append(("recording (Master._row per step)", recording * per))
    own = total - sum(v for _, v in rows[:len(comps)]) - plant * per - recording * per
    rows.append(("orchestrator's own bookkeeping (stepping less all of the above)", own))
    width = max(len(r[0]) for r in rows) + 2
    print(f"closed-loop walk, {args.seconds:g} s, {steps} steps of 10 ms; best of "
          f"{args.repeat}; timer cost {tc * 1e9:.0f} ns, subtracted")
    print(f"{'':{width}s}  us/step   share")
    for name, v in rows:
        print(f"{name:{width}s}  {v:7.2f}  {100 * v / total:5.1f} %")
    print(f"{'sum = stepping time of the plain run':{width}s}  {total:7.2f}  100.0 %")
    print(f"plant in the loop (its FMI calls) {plant * per:.2f} us/step against "
          f"{fmu * per:.2f} replayed")
    print(f"plant Python around pymunk per substep: {(plain - physics) / substeps * 1e6:.2f} us"
          f" (model), {(adapter - physics) / substeps * 1e6:.2f} us (model + adapter); pymunk "
          f"{physics / substeps * 1e6:.2f} us per substep")
    print(f"whole run incl. loading {min(whole):.3f} s = {args.seconds / min(whole):.0f}x real "
          f"time; stepping {loop:.3f} s = {args.seconds / loop:.0f}x")
    if other:
        w = min(m["wall_time_s"] for m in other)
        s = min(m["stepping_wall_time_s"] for m in other)
        print(f"with plant {args.compare_plant}: whole run {w:.3f} s = {args.seconds / w:.0f}x,"
              f" stepping {s:.3f} s = {args.seconds / s:.0f}x")


if __name__ == "__main__":
    main()
