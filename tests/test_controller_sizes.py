"""The C blocks take every size from the TOML: built with another PREVIEW_LENGTH they still
match their references, and an array whose count disagrees with the loops fails to compile.

The builds go to a temporary folder (five builds, some minutes): a C loop or buffer
still sized 100 would read or write past the 37 preview variables and so disturb the
variables stored after them (gain_state, gain_disturbance, ...), which the comparisons see.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from controller_fmu import GaitPlanner, Mpc, MpcConstrained, PreviewControl, spec
from controller_fmu.build import Block, block_from_spec, build_fmu, load_block
from controller_fmu.targets import LINUX
from orchestrator.instance import FmuInstance
from tests.controller_helpers import GENERATOR_OUTPUTS, T, step_through

pytestmark = pytest.mark.slow  # four FMU builds

N = 37  # another preview length than shared.toml's
assert N != spec.PREVIEW_LENGTH
STEPS = 250


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("fmus")
    names = ("GaitPlanner", "Mpc", "PreviewControl", "MpcConstrained")
    return {name: build_fmu(linux_only(load_block(name, {"PREVIEW_LENGTH": N})), out)
            for name in names}


def linux_only(block: Block) -> Block:
    """The block built for this platform only (the one these tests run)."""
    return dataclasses.replace(block, targets=(LINUX,))


def plan(k: int) -> dict:
    return GaitPlanner(step_time=0.3, step_length=0.12, double_support_time=0.05).outputs(
        k * T, horizon=N)


def inputs(name: str) -> list[dict]:
    rows = []
    for k in range(STEPS):
        p = plan(k)
        row = dict(zip(spec.preview_names("zmp_preview", N), p["zmp_preview"], strict=True))
        if name == "PreviewControl":
            row["zmp_ref"] = p["zmp_ref"]
        if name == "MpcConstrained":
            for side in ("min", "max"):
                base = f"support_{side}_preview"
                row |= dict(zip(spec.preview_names(base, N), p[base], strict=True))
        rows.append(row)
    return rows


def test_the_model_description_has_the_other_length(built: dict[str, Path]) -> None:
    md = read_model_description(str(built["Mpc"]))
    variables = {v.name: v for v in md.modelVariables}
    assert f"zmp_preview[{N}]" in variables and f"zmp_preview[{N + 1}]" not in variables
    assert f"gain_ref[{N}]" in variables and f"gain_ref[{N + 1}]" not in variables
    assert int(variables["horizon"].start) == N and int(variables["horizon"].max) == N


def test_gait_planner_previews(built: dict[str, Path]) -> None:
    names = [*spec.preview_names("zmp_preview", N), *spec.preview_names("support_max_preview", N),
             "stance", "zmp_ref"]
    with FmuInstance(built["GaitPlanner"]) as fmu:
        fmu.initialize({"step_time": 0.3, "step_length": 0.12, "double_support_time": 0.05})
        for k in range(STEPS):
            got = fmu.get_many(names)
            p = plan(k)
            np.testing.assert_allclose([got[n] for n in names[:N]], p["zmp_preview"],
                                       atol=1e-12)
            np.testing.assert_allclose([got[n] for n in names[N:2 * N]],
                                       p["support_max_preview"], atol=1e-12)
            assert got["stance"] == p["stance"]
            assert got["zmp_ref"] == pytest.approx(p["zmp_ref"], abs=1e-12)
            fmu.do_step(T)


@pytest.mark.parametrize(("name", "reference", "gains"), [
    ("Mpc", Mpc, "gain_ref"), ("PreviewControl", PreviewControl, "gain_preview"),
    ("MpcConstrained", MpcConstrained, "gain_ref")])
def test_com_generator_matches_its_reference(built: dict[str, Path], name: str,
                                             reference: type, gains: str) -> None:
    ref = reference(horizon=N)
    with FmuInstance(built[name]) as fmu:
        fmu.initialize()
        got = fmu.get_many([*spec.preview_names(gains, N), "gain_state[1]", "gain_state[3]",
                            "gain_disturbance"])
        c = step_through(fmu, inputs(name), GENERATOR_OUTPUTS)
        assert not fmu.errors(), fmu.errors()
    np.testing.assert_allclose([got[n] for n in spec.preview_names(gains, N)],
                               getattr(ref, gains), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose([got["gain_state[1]"], got["gain_state[3]"]],
                               ref.gain_state[[0, 2]], rtol=1e-9)
    assert got["gain_disturbance"] == pytest.approx(ref.gain_disturbance, rel=1e-9)
    py = step_through(ref, inputs(name), GENERATOR_OUTPUTS)
    for output in ("com_x", "zmp", "com_jerk"):
        np.testing.assert_allclose(c[output], py[output], rtol=1e-7, atol=1e-9, err_msg=output)


def test_an_array_shorter_than_the_loop_over_it_does_not_compile(tmp_path: Path) -> None:
    """GaitPlanner fills its three previews in one loop: a support preview of another count
    than zmp_preview stops the compile at the static assertion instead of writing past it."""
    tables, text = spec.read("GaitPlanner")
    tables = copy.deepcopy(tables)
    for entry in tables["variable"]:
        if entry["name"] == "support_min_preview":
            entry["count"] = N
    block = block_from_spec(tables, text + "short", "GaitPlanner (test)")
    with pytest.raises(RuntimeError, match="static_assert_support_min_preview_length"):
        build_fmu(linux_only(block), tmp_path)
