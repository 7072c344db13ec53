"""QP solvers for MpcConstrained's per-step QP (N = 100), and the C FMU's doStep, compared.

    .venv/bin/python -m benchmarks.bench_qp [--cases walk,push] [--repeat K] [--json PATH]

1. Records the QP of every 10 ms step of a few closed-loop runs: MpcConstrained.qp builds it,
   MpcConstrained.solve (quadprog) gives the reference U, the MPC applies the first jerk.
2. Re-solves each sequence in order with DAQP, OSQP, ProxSuite and quadprog through qpsolvers
   (a new problem every step) and through the solvers' own persistent APIs, warm-started.
3. Steps fmus/MpcConstrained.fmu (DAQP in C) through the same inputs, warm_start 0, 1, 2.
Times are per QP in µs: perf_counter_ns around the solve call only (for a persistent API the
update of f and the bounds plus the solve; for the FMU fmi2DoStep alone), the best of
--repeat runs of the whole sequence, garbage collector off. ΔU0 is the first jerk's
difference from the reference's (m/s³), ZMP violation the worst excess over the ZMP rows (m).

The push cases stand (GaitPlanner(n_steps=0)) on the plant NaoSagittal with AngularMomentum
(offset mode, gain 0.3 m/rad) and a 1 s rectangular push at 5 s, the largest of --forces the
plant survives. An MPC applying its solution from the plant's measured state diverges on this
plant within 1 s, push or not (case push-closed records that run, feedback = replace, until
the fall: QPs with up to ~100 active rows); so in push and push-bounded the applied MPC runs on
its model state and the QP recorded is the one a feedback MPC (feedback = replace) faces at
the plant's measured com_x, com_vx, com_ax. The FMU gets the recorded measured state with
feedback = replace in all three. Case push-anchored closes the loop with feedback = anchored
(the measured x, ẋ, the model's acceleration and the disturbance estimate, the plant's
pivoting): the FMU gets the recorded measured state and pivoting with feedback = anchored.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import json
import os
import platform
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from ctypes import c_double, c_int, c_uint
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from time import perf_counter_ns

import daqp
import numpy as np
import osqp
import proxsuite
import qpsolvers
import scipy.sparse as sp

from benchmarks.monolithic import am_command, plant_inputs
from controller_fmu import AngularMomentum, GaitPlanner, MpcConstrained, Push
from controller_fmu.mpc_constrained import QP
from controller_fmu.spec import PREVIEW_LENGTH, AngularMomentumMode, PushShape, preview_names
from orchestrator.instance import FmuInstance
from plant_fmu.model import NaoSagittal

T = 0.01  # s, control period
FMU = Path(__file__).parent.parent / "fmus" / "MpcConstrained.fmu"
STAND = GaitPlanner(n_steps=0)


@dataclass(frozen=True)
class Case:
    """A run to record: plan, length (s), on the plant with the push or model-only, and the
    MPC's optional bounds (zmp_margin in m, jerk_max in m/s³)."""

    gait: GaitPlanner
    seconds: float
    plant: bool = False  # stand on the plant with the push; QPs from the measured state
    closed: bool = False  # the applied MPC itself takes the measured state (replace)
    zmp_margin: float = 0.0
    jerk_max: float = 0.0
    anchored: bool = False  # the applied MPC closes the loop with feedback = anchored

    def mpc(self, feedback: str = "off") -> MpcConstrained:
        """A fresh MpcConstrained with this case's bounds."""
        return MpcConstrained(feedback=feedback, zmp_margin=self.zmp_margin,
                              jerk_max=self.jerk_max)

    @property
    def fmu_feedback(self) -> int:
        """The FMU's feedback for the recorded inputs: anchored, replace (the measured
        state) or off."""
        return 2 if self.anchored else 1 if self.plant else 0


CASES = {
    "walk": Case(GaitPlanner(), 7.0),
    "fast-walk": Case(GaitPlanner(step_time=0.3, step_length=0.12, double_support_time=0.05),
                      6.0),
    "push": Case(STAND, 10.0, plant=True),
    "push-bounded": Case(STAND, 10.0, plant=True, zmp_margin=0.005, jerk_max=50.0),
    "push-closed": Case(STAND, 10.0, plant=True, closed=True),
    "push-anchored": Case(STAND, 10.0, plant=True, anchored=True),
}
DEFAULT_CASES = "walk,fast-walk,push,push-bounded,push-closed,push-anchored"


@dataclass
class Recording:
    """Every step's QP inputs (state in m, m/s, m/s²; previews in m), QP and reference U."""

    case: Case
    force: float
    states: list[np.ndarray] = field(default_factory=list)
    previews: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    qps: list[QP] = field(default_factory=list)
    ref: list[np.ndarray | None] = field(default_factory=list)
    ref_active: list[int] = field(default_factory=list)
    pivoting: list[bool] = field(default_factory=list)  # the plant's, as the FMU gets it
    fell_at: float | None = None


def control(mpc: MpcConstrained, x: np.ndarray, previews: tuple, disturbance: float = 0.0,
            ) -> tuple[QP, np.ndarray | None, int, float]:
    """MpcConstrained's QP at state x (and disturbance acceleration, m/s²) and its reference
    solution (MpcConstrained.solve, by quadprog): (QP, U or None, active rows, the jerk
    MpcConstrained.step applies, m/s³)."""
    qp = mpc.qp(x, *previews, disturbance)
    u, _, active = mpc.solve(qp)
    return qp, u, active, (float(u[0]) if u is not None
                           else mpc.jerk(x, previews[0], disturbance))


def record(case: Case, force: float) -> Recording:
    """Run the case's loop (monolithic.py's order) and keep each step's QP; force in N.
    The MPC steps as MpcConstrained.step does, keeping the reference solution too."""
    rec = Recording(case, force)
    mpc = case.mpc("anchored" if case.anchored else "replace" if case.closed else "off")
    push = Push(t_start=5.0, duration=1.0, force=force, shape=PushShape.RECTANGLE)
    am = AngularMomentum(enabled=True, mode=AngularMomentumMode.OFFSET, gain=0.3)
    plant = NaoSagittal() if case.plant else None
    sensed = plant.outputs() if plant else {}
    for k in range(round(case.seconds / T)):
        t = (k + 1) * T
        plan = gait_outputs(case.gait, t)
        # the previews as the block aligns them with its prediction rows (the plan at the
        # step's start, t − T; the block's own shift, docs/controllers.md#preview-timing)
        aligned = gait_outputs(case.gait, t - T)
        previews = (aligned["zmp_preview"], aligned["support_min_preview"],
                    aligned["support_max_preview"])
        measured = np.array([sensed["com_x"], sensed["com_vx"], sensed["com_ax"]]) if plant \
            else None
        pivoting = bool(sensed.get("pivoting", False))
        if case.anchored:
            s = mpc.feedback_state(measured, pivoting)
            qp, u, active, jerk = control(mpc, s, previews, mpc.disturbance_acc)
            mpc.advance(s, jerk)
            x = measured
        else:
            x = measured if case.closed else mpc.state
            qp, u, active, jerk = control(mpc, x, previews)
            mpc.advance(x, jerk)
        rec.pivoting.append(pivoting)
        if plant and not case.closed and not case.anchored:
            # record the QP a feedback MPC faces at the plant's state
            x = measured
            qp, u, active, _ = control(mpc, x, previews)
        for seq, v in ((rec.states, x), (rec.previews, previews), (rec.qps, qp),
                       (rec.ref, u), (rec.ref_active, active)):
            seq.append(v)
        if plant is None:
            continue
        cmd = am_command(am, sensed, mpc.outputs())
        plant.step(plant_inputs(cmd, plan, push.push_force(t)), T)
        sensed = plant.outputs()
        if sensed["fallen"]:
            rec.fell_at = t
            break
    return rec


_PLANS: dict[tuple[GaitPlanner, int], dict] = {}


def gait_outputs(gait: GaitPlanner, t: float) -> dict:
    """GaitPlanner.outputs(t), cached (the push cases share one plan)."""
    key = (gait, round(t / T))
    if key not in _PLANS:
        _PLANS[key] = gait.outputs(t)
    return _PLANS[key]


# --------------------------------------------------------------------------- solvers
# A candidate is built per run of a sequence, make(rec) -> step, and solves one QP:
# step(qp) -> (solve time in ns, U or None if not solved, iterations or 0 if unknown).
Step = Callable[[QP], tuple[int, np.ndarray | None, int]]
Make = Callable[[Recording], Step]

OSQP_SETTINGS = {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iter": 100_000, "polish": True}
PROXQP_SETTINGS = {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 1000}
DAQP_ACTIVE, DAQP_LOWER = 1, 2  # DAQP's sense bits
ITER_LIMIT = 1000  # the FMU's qp_max_iterations default


def split(qp: QP, jerk_bounds: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                              np.ndarray | None, np.ndarray | None]:
    """(rows, lower, upper, lb, ub): the jerk rows (the last N, if bounded) as lb/ub."""
    if not jerk_bounds:
        return qp.G, qp.lower, qp.upper, None, None
    n = qp.H.shape[0]
    return qp.G[:-n], qp.lower[:-n], qp.upper[:-n], qp.lower[-n:], qp.upper[-n:]


def via_qpsolvers(solver: str, **settings: float) -> Make:
    """qpsolvers.solve_qp, a new problem every step: two-sided rows as G U ≤ h, jerk bounds
    as lb/ub."""
    def make(rec: Recording) -> Step:
        def step(qp: QP) -> tuple[int, np.ndarray | None, int]:
            rows, lo, up, lb, ub = split(qp, rec.case.jerk_max > 0)
            G, h = np.vstack([rows, -rows]), np.concatenate([up, -lo])
            t0 = perf_counter_ns()
            u = qpsolvers.solve_qp(qp.H, qp.f, G, h, lb=lb, ub=ub, solver=solver, **settings)
            return perf_counter_ns() - t0, u, 0
        return step
    return make


class DaqpModel:
    """daqp.Model set up on the first QP; each later step updates f and the bounds, with the
    starting working set the FMU uses (warm_start 0 empty, 1 the last optimal set, 2 that set
    shifted by one sample). Jerk bounds are DAQP simple bounds, as in the FMU."""

    def __init__(self, rec: Recording, warm_start: int) -> None:
        self.model, self.warm_start, self.lam = daqp.Model(), warm_start, None
        self.n, self.jerk_bounds = rec.case.mpc().horizon, rec.case.jerk_max > 0

    def sense(self, m: int) -> np.ndarray:
        """Starting working set (DAQP sense bits) of m constraints from the last multipliers
        (none after a failed solve, as in the FMU)."""
        if self.lam is None or self.warm_start == 0:
            return np.zeros(m, dtype=np.intc)
        s = np.where(self.lam != 0, DAQP_ACTIVE, 0) | np.where(self.lam < 0, DAQP_LOWER, 0)
        if self.warm_start == 2:  # constraint j at k+1 is constraint j+1 at k, in each block
            blocks = s.reshape(-1, self.n)
            blocks[:, :-1], blocks[:, -1] = blocks[:, 1:].copy(), 0
        return s.astype(np.intc)

    def __call__(self, qp: QP) -> tuple[int, np.ndarray | None, int]:
        """Solve one QP."""
        rows, lo, up, lb, ub = split(qp, self.jerk_bounds)
        if lb is not None:  # the first entries of DAQP's bounds are the simple bounds
            lo, up = np.concatenate([lb, lo]), np.concatenate([ub, up])
        sense = self.sense(len(lo))
        if self.lam is None:  # setup (factoring H) once, not timed
            self.model.setup(qp.H, qp.f, rows, up, lo, sense)
            self.model.settings = {"iter_limit": ITER_LIMIT}
            t0 = perf_counter_ns()
        else:
            t0 = perf_counter_ns()
            self.model.update(f=qp.f, bupper=up, blower=lo, sense=sense)
        u, _, flag, info = self.model.solve()
        dt = perf_counter_ns() - t0
        self.lam = np.array(info["lam"]) if flag > 0 else np.zeros(len(lo))
        return dt, (np.array(u) if flag > 0 else None), int(info["iterations"])


class OsqpWarm:
    """osqp.OSQP set up on the first QP (not timed); each later step update(q, l, u) and
    solve, warm-started from the last solution (warm_starting), or from zero after a failure."""

    def __init__(self, rec: Recording, **settings: float) -> None:
        self.prob, self.settings, self.ok = None, settings, True

    def __call__(self, qp: QP) -> tuple[int, np.ndarray | None, int]:
        """Solve one QP."""
        if self.prob is None:
            self.prob = osqp.OSQP()
            self.prob.setup(sp.csc_matrix(np.triu(qp.H)), qp.f, sp.csc_matrix(qp.G), qp.lower,
                            qp.upper, verbose=False, warm_starting=True, **self.settings)
            t0 = perf_counter_ns()
        else:
            if not self.ok:
                self.prob.warm_start(x=np.zeros(len(qp.f)), y=np.zeros(len(qp.lower)))
            t0 = perf_counter_ns()
            self.prob.update(q=qp.f, l=qp.lower, u=qp.upper)
        res = self.prob.solve(raise_error=False)
        dt = perf_counter_ns() - t0
        self.ok = res.info.status_val == osqp.SolverStatus.OSQP_SOLVED
        return dt, (np.array(res.x) if self.ok else None), int(res.info.iter)


class ProxqpWarm:
    """proxsuite.proxqp.dense.QP initialised on the first QP (not timed); each later step
    update(g, l, u) and solve, warm-started with the previous result if that one was solved
    (from an infeasible one ProxQP declares feasible QPs infeasible and can take seconds)."""

    def __init__(self, rec: Recording, **settings: float) -> None:
        self.qp, self.settings, self.ok = None, settings, True

    def __call__(self, qp: QP) -> tuple[int, np.ndarray | None, int]:
        """Solve one QP."""
        if self.qp is None:
            self.qp = proxsuite.proxqp.dense.QP(qp.H.shape[0], 0, qp.G.shape[0])
            for name, value in self.settings.items():
                setattr(self.qp.settings, name, value)
            self.qp.init(qp.H, qp.f, None, None, qp.G, qp.lower, qp.upper)
            t0 = perf_counter_ns()
        else:
            guess = proxsuite.proxqp.InitialGuess
            self.qp.settings.initial_guess = guess.WARM_START_WITH_PREVIOUS_RESULT if self.ok \
                else guess.NO_INITIAL_GUESS
            t0 = perf_counter_ns()
            self.qp.update(g=qp.f, l=qp.lower, u=qp.upper)
        self.qp.solve()
        dt = perf_counter_ns() - t0
        info = self.qp.results.info
        self.ok = info.status == proxsuite.proxqp.PROXQP_SOLVED
        return dt, (self.qp.results.x.copy() if self.ok else None), int(info.iter)


CANDIDATES: dict[str, Make] = {
    "qpsolvers daqp": via_qpsolvers("daqp"),
    "qpsolvers osqp": via_qpsolvers("osqp", **OSQP_SETTINGS),
    "qpsolvers proxqp": via_qpsolvers("proxqp", **PROXQP_SETTINGS),
    "qpsolvers quadprog": via_qpsolvers("quadprog"),
    **{f"daqp.Model ws{w}": partial(DaqpModel, warm_start=w) for w in (0, 1, 2)},
    "osqp warm": partial(OsqpWarm, **OSQP_SETTINGS),
    "proxqp warm": partial(ProxqpWarm, **PROXQP_SETTINGS),
}


def run_candidate(make: Make, rec: Recording, repeat: int) -> dict:
    """Solve the sequence in order `repeat` times; per-QP best time and the last run's U."""
    times = np.full(len(rec.qps), np.iinfo(np.int64).max)
    for _ in range(repeat):
        step, sols, iters = make(rec), [], []
        for k, qp in enumerate(rec.qps):
            dt, u, it = step(qp)
            times[k] = min(times[k], dt)
            sols.append(u)
            iters.append(it)
    return summarise(rec, times, [None if u is None else u[0] for u in sols], iters,
                     [zmp_violation(qp, u) for qp, u in zip(rec.qps, sols, strict=True)])


def zmp_violation(qp: QP, u: np.ndarray | None) -> float:
    """Worst excess (m) of the predicted ZMP over its bounds; nan without a solution."""
    if u is None:
        return float("nan")
    n = len(qp.f)  # the first N rows of G are the ZMP rows
    z = qp.G[:n] @ u
    return float(max(0.0, np.max(z - qp.upper[:n]), np.max(qp.lower[:n] - z)))


def summarise(rec: Recording, times_ns: np.ndarray, u0: list[float | None], iters: list[int],
              violation: list[float] | None) -> dict:
    """Statistics of one candidate on one case: times in µs, ΔU0 in m/s³, violation in m."""
    us = np.asarray(times_ns, dtype=float) / 1e3
    du0 = [abs(a - r[0]) for a, r in zip(u0, rec.ref, strict=True)
           if a is not None and r is not None]
    viol = [v for v in (violation or []) if np.isfinite(v)]
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)),
            "worst_us": float(us.max()), "worst_at_step": int(us.argmax()),
            "failures": sum(a is None for a in u0), "max_iterations": max(iters),
            "max_du0": max(du0, default=float("nan")),
            "max_zmp_violation": max(viol, default=float("nan")) if violation else None,
            "per_qp": {"time_us": us.round(3).tolist(), "iterations": list(iters),
                       "solved": [a is not None for a in u0]}}


# --------------------------------------------------------------------------- the C FMU
class PlantLoop:
    """The plant, AngularMomentum and the push of a recorded case, closed around the FMU
    (feedback = anchored keeps state of its own, so replaying the recorded measured state
    open loop drifts away from the recording: the FMU is timed in its own closed loop
    instead, and its ΔU0 is not compared)."""

    def __init__(self, rec: Recording) -> None:
        self.rec, self.plant = rec, NaoSagittal()
        self.am = AngularMomentum(enabled=True, mode=AngularMomentumMode.OFFSET, gain=0.3)
        self.push = Push(t_start=5.0, duration=1.0, force=rec.force, shape=PushShape.RECTANGLE)
        self.sensed = self.plant.outputs()
        self.fallen = False

    def measured(self) -> tuple[np.ndarray, bool]:
        """The plant's (com_x, com_vx, com_ax) and pivoting now."""
        s = self.sensed
        return np.array([s["com_x"], s["com_vx"], s["com_ax"]]), bool(s["pivoting"])

    def step(self, k: int, command: list[float]) -> None:
        """Step AM and the plant over step k with the FMU's (com_x, com_vx, com_ax)."""
        s, t = self.sensed, (k + 1) * T
        cmd = am_command(self.am, s, dict(zip(("com_x", "com_vx", "com_ax"), command,
                                              strict=True)))
        plan = gait_outputs(self.rec.case.gait, t)
        self.plant.step(plant_inputs(cmd, plan, self.push.push_force(t)), T)
        self.sensed = self.plant.outputs()
        self.fallen = bool(self.sensed["fallen"])


def run_fmu(rec: Recording, warm_start: int, repeat: int) -> dict:
    """Step the FMU through the recorded inputs; per-step best doStep time of `repeat` runs."""
    times = np.full(len(rec.qps), np.iinfo(np.int64).max)
    for _ in range(repeat):
        with FmuInstance(FMU, name="bench") as fmu:
            fmu.initialize({"feedback": rec.case.fmu_feedback, "warm_start": warm_start,
                            "zmp_margin": rec.case.zmp_margin, "jerk_max": rec.case.jerk_max})
            names = (preview_names("zmp_preview") + ["com_x_meas", "com_vx_meas", "com_ax_meas"]
                     + preview_names("support_min_preview")
                     + preview_names("support_max_preview"))
            vr_in = (c_uint * len(names))(*[fmu.variables[n].valueReference for n in names])
            buf = (c_double * len(names))()
            view = np.ctypeslib.as_array(buf)
            vr_int = (c_uint * 2)(*[fmu.variables[n].valueReference
                                    for n in ("qp_status", "qp_iterations")])
            vr_jerk = (c_uint * 1)(fmu.variables["com_jerk"].valueReference)
            ints, jerk = (c_int * 2)(), (c_double * 1)()
            vr_pivoting = (c_uint * 1)(fmu.variables["pivoting"].valueReference)
            dll, comp = fmu.fmu.dll, fmu.fmu.component
            status, iters, u0 = [], [], []
            loop = PlantLoop(rec) if rec.case.anchored else None
            vr_cmd = (c_uint * 3)(*[fmu.variables[n].valueReference
                                    for n in ("com_x", "com_vx", "com_ax")])
            cmd = (c_double * 3)()
            for k, (x, (zmp, lo, hi)) in enumerate(zip(rec.states, rec.previews, strict=True)):
                pivoting = rec.pivoting[k]
                if loop is not None:  # the FMU's own closed loop: the plant's state now
                    if loop.fallen:
                        break
                    x, pivoting = loop.measured()
                n = PREVIEW_LENGTH
                view[:n], view[n:n + 3], view[n + 3:2 * n + 3], view[2 * n + 3:] = zmp, x, lo, hi
                dll.fmi2SetReal(comp, vr_in, len(names), buf)
                dll.fmi2SetBoolean(comp, vr_pivoting, 1, (c_int * 1)(pivoting))
                t0 = perf_counter_ns()
                rc = dll.fmi2DoStep(comp, k * T, T, 1)
                dt = perf_counter_ns() - t0
                if rc > 1:
                    raise RuntimeError(f"fmi2DoStep returned {rc}: {fmu.errors()}")
                times[k] = min(times[k], dt)
                dll.fmi2GetInteger(comp, vr_int, 2, ints)
                dll.fmi2GetReal(comp, vr_jerk, 1, jerk)
                status.append(ints[0])
                iters.append(ints[1])
                u0.append(jerk[0] if ints[0] == 0 and loop is None else None)
                if loop is not None:
                    dll.fmi2GetReal(comp, vr_cmd, 3, cmd)
                    loop.step(k, list(cmd))
    stepped = len(status)  # fewer than recorded if the FMU's own closed loop fell
    out = summarise(rec, times[:stepped], u0 + [None] * (len(rec.qps) - stepped),
                    iters, None)
    out["failures"] = sum(s != 0 for s in status)
    return out


# --------------------------------------------------------------------------- report
def machine() -> dict:
    """Platform, CPU model and count, Python and solver versions, date."""
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
            "platform": platform.platform(), "cpu": cpu, "cpu_count": os.cpu_count(),
            "load_average": [round(x, 2) for x in os.getloadavg()],
            "python": platform.python_version(),
            "versions": {"qpsolvers": qpsolvers.__version__, "osqp": osqp.__version__,
                         "proxsuite": proxsuite.__version__, "numpy": np.__version__},
            "settings": {"osqp": OSQP_SETTINGS, "proxqp (dense)": PROXQP_SETTINGS,
                         "daqp": f"defaults (primal_tol 1e-6), daqp.Model iter_limit "
                                 f"{ITER_LIMIT} as the FMU's qp_max_iterations",
                         "quadprog": "none"}}


@contextmanager
def c_stdout_silenced() -> Iterator[None]:
    """Send file descriptor 1 to /dev/null (OSQP's C code prints despite verbose=False)."""
    sys.stdout.flush()
    saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    try:
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def fmt(v: float | None, spec: str) -> str:
    """A number for the table, '—' when missing."""
    return "—" if v is None or (isinstance(v, float) and np.isnan(v)) else format(v, spec)


def table(results: dict[str, dict[str, dict]]) -> str:
    """The markdown table, one row per case and solver/mode."""
    lines = ["| case | solver / mode | median µs | p99 µs | worst µs | fails | max iter "
             "| max ΔU0 m/s³ | max ZMP viol m |", "|---|---|--:|--:|--:|--:|--:|--:|--:|"]
    for case, rows in results.items():
        for name, r in rows.items():
            lines.append(
                f"| {case} | {name} | {r['median_us']:.0f} | {r['p99_us']:.0f} "
                f"| {r['worst_us']:.0f} | {r['failures']} | {r['max_iterations'] or '—'} "
                f"| {fmt(r['max_du0'], '.1e')} | {fmt(r['max_zmp_violation'], '.1e')} |")
    return "\n".join(lines)


def record_cases(names: list[str], forces: list[float]) -> tuple[dict[str, Recording], dict]:
    """Record the selected cases; the push is the largest of `forces` (N) the plant survives
    in case push."""
    trials = {}
    if any(CASES[n].plant for n in names):
        for f in sorted(forces):
            trials[f] = record(CASES["push"], f)
        standing = [f for f, r in trials.items() if r.fell_at is None]
        force = max(standing) if standing else min(forces)
    else:
        force = 0.0
    recs = {n: trials[force] if n == "push" and trials else
            record(CASES[n], force if CASES[n].plant else 0.0) for n in names}
    return recs, {"push_force_N": force,
                  "push_trials": {f: r.fell_at for f, r in trials.items()}}


def benchmark(recs: dict[str, Recording], repeat: int) -> tuple[dict, dict]:
    """(case facts, results[case][solver/mode]) of every candidate and the FMU on each case."""
    cases: dict[str, dict] = {}
    results: dict[str, dict[str, dict]] = {}
    gc.collect()
    gc.disable()
    try:
        with c_stdout_silenced():
            for n, rec in recs.items():
                cases[n] = {"qps": len(rec.qps), "rows": rec.qps[0].G.shape[0],
                            "ref_failures": sum(u is None for u in rec.ref),
                            "ref_max_active": max(rec.ref_active), "fell_at_s": rec.fell_at,
                            "push_N": rec.force if rec.case.plant else None}
                results[n] = {name: run_candidate(make, rec, repeat)
                              for name, make in CANDIDATES.items()}
                for w in (0, 1, 2):
                    results[n][f"FMU doStep ws{w}"] = run_fmu(rec, w, repeat)
    finally:
        gc.enable()
    return cases, results


def report(info: dict, cases: dict, results: dict, repeat: int) -> None:
    """Print the machine, the settings, the cases and the results table (markdown)."""
    print(f"# bench_qp — {info['date']}\n")
    print(f"{info['platform']}, {info['cpu']}, {info['cpu_count']} CPUs, load average "
          f"{info['load_average']} at the start, Python {info['python']}; timings: best of "
          f"{repeat} run(s) per QP")
    print("settings: " + "; ".join(f"{k} {v}" for k, v in info["settings"].items()))
    push = info["push"]
    if push["push_trials"]:
        print(f"push: {push['push_force_N']:g} N for 1 s at 5 s (tried, N: fell at s: "
              f"{ {f: t and round(t, 2) for f, t in push['push_trials'].items()} })")
    print("\n| case | QPs | rows | max active (ref) | ref fails | plant fell at s |")
    print("|---|--:|--:|--:|--:|--:|")
    for n, c in cases.items():
        print(f"| {n} | {c['qps']} | {c['rows']} | {c['ref_max_active']} | "
              f"{c['ref_failures']} | {fmt(c['fell_at_s'], '.2f')} |")
    print()
    print(table(results))
    print("\nfails: no solution or status not solved (FMU: qp_status != 0); max iter: the "
          "solver's iterations (— : qpsolvers does not report them); ΔU0: vs the reference "
          "(MpcConstrained.solve, quadprog in ZMP coordinates) where both solved; ZMP viol: "
          "worst excess of the ZMP rows over their bounds (the FMU outputs U0 only). Load "
          f"average at the end: {[round(x, 2) for x in os.getloadavg()]}")


def main() -> None:
    """Record, solve, time, print and optionally write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=DEFAULT_CASES,
                        help=f"comma-separated, of {', '.join(CASES)} (default {DEFAULT_CASES})")
    parser.add_argument("--repeat", type=int, default=1, help="best of K timings per QP")
    parser.add_argument("--forces", default="8,10", help="push forces to try (N)")
    parser.add_argument("--json", type=Path, help="write the raw numbers here")
    args = parser.parse_args()
    names = args.cases.split(",")
    for n in names:
        if n not in CASES:
            parser.error(f"unknown case {n!r}")
    warnings.filterwarnings("ignore")  # qpsolvers warns on every failed solve
    info = machine()
    recs, info["push"] = record_cases(names, [float(f) for f in args.forces.split(",")])
    cases, results = benchmark(recs, args.repeat)
    report(info, cases, results, args.repeat)
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "cases": cases, "results": results},
                                        indent=1, default=float) + "\n")


if __name__ == "__main__":
    main()
