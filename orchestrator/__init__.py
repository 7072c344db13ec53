"""The co-simulation orchestrator: run systems of FMUs described in SSP, built on FMPy.

    import orchestrator
    result = orchestrator.run("fmus/walk_mpc.ssp", stop_time=10.0)
    result.data["plant.theta"]          # NumPy structured array: time, component.port, ...

The flow is short: `system.load_system` reads the SSP with FMPy and checks the wiring,
`master.Master` orders the components, steps them and records the results.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from orchestrator.master import AlgebraicLoop, Master, RunResult
from orchestrator.system import SystemProblems, load_system

__all__ = ["AlgebraicLoop", "Master", "RunResult", "SystemProblems", "load_system", "run"]


def run(system: str | Path, *, start_time: float = 0.0, stop_time: float = 10.0,
        step: float = 0.01, parameter_sets: Sequence[str | Path] = (),
        set: Mapping[str, object] | None = None,  # noqa: A002 - mirrors --set
        replace: Mapping[str, str | Path] | None = None, master: str = "gauss-seidel",
        record: Sequence[str] | None = None, output: str | Path | None = None,
        allow_short_last_step: bool = False, stop_on: str | None = None) -> RunResult:
    """Run an SSP system (.ssp or .ssd) and return its results (times in s, SI values).

    parameter_sets are .ssv files applied in order, then `set` ({"comp.var": value});
    `replace` swaps a component's FMU ({"com": "fmus/PreviewControl.fmu"}); `output` writes a
    CSV as the run goes, with a JSON sidecar (FMUs, GUIDs, parameters, master settings);
    `stop_on` names a Boolean output (e.g. "plant.fallen") that ends the run when it is true.
    """
    with load_system(system, parameter_sets, dict(set or {}), dict(replace or {})) as sys_:
        m = Master(sys_, start_time, stop_time, step, master, record, allow_short_last_step,
                   stop_on)
        return m.run(output)
