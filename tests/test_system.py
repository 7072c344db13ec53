"""The closed-loop systems: the co-simulation against the same blocks in one Python loop."""

from __future__ import annotations

import numpy as np
import pytest
from lxml import etree

import orchestrator
from benchmarks.monolithic import run_direct
from orchestrator.__main__ import main as cli
from tests.paths import ROOT

WALK = ROOT / "ssp" / "walk_mpc.ssd"
WALK_SET = ROOT / "ssp" / "parameters" / "walk.ssv"


def test_cosimulation_equals_the_monolithic_loop() -> None:
    """The C FMUs and the plant FMU under the Gauss-Seidel master, against the Python
    references and the plant class stepped by hand in the same order: the orchestrator adds
    nothing and loses nothing (the C blocks agree with their references to 1e-9 m)."""
    result = orchestrator.run(WALK, stop_time=3.0, parameter_sets=[WALK_SET])
    assert result.completed, result.stop_reason
    np.testing.assert_allclose(result.data["plant.com_x"][1:], run_direct(3.0), rtol=0,
                               atol=1e-9)


def test_walk_systems_are_fully_wired() -> None:
    for name in ("walk_mpc", "walk_preview"):
        with orchestrator.load_system(ROOT / "ssp" / f"{name}.ssd") as system:
            assert list(system.components) == ["gait", "com", "am", "push", "plant"]
            assert system.warnings == []  # every input of every block is driven
    with orchestrator.load_system(WALK) as system:
        assert orchestrator.master.gauss_seidel_order(system) == [
            "gait", "push", "com", "am", "plant"]


def test_preview_control_walks_in_the_same_slot() -> None:
    result = orchestrator.run(ROOT / "ssp" / "walk_preview.ssd", stop_time=7.0,
                              parameter_sets=[WALK_SET])
    assert result.completed and not result.data["plant.fallen"].any()
    assert result.data["plant.com_x"][-1] == pytest.approx(0.30, abs=2e-3)


def test_diagram_routes_the_feedback_wires_below(tmp_path: object) -> None:
    svg = tmp_path / "walk.svg"
    assert cli(["diagram", str(WALK), "-o", str(svg)]) == 0
    lines = list(etree.parse(str(svg)).getroot().iter("{http://www.w3.org/2000/svg}polyline"))
    feedback = [p for p in lines if p.get("stroke") == "#b03030"]
    # theta, theta_rate, com_x, com_vx, com_ax, pivoting, cop_x from the plant
    assert len(feedback) == 7
