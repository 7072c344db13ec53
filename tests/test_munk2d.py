"""The vendored Munk2D (src/plant_fmu/munk2d, pymunk 7.4.0's engine) compiled as the native
plant compiles it, and the plant's space built in C (src/plant_fmu/c/nao_space.c), against
pymunk: the closed-loop runs of the Python plant are recorded (everything the model sets
before each cpSpaceStep) and replayed in C, and every body's state after every substep must
equal pymunk's bit for bit. An independent result: pymunk's wheel is another build of the
engine (manylinux, gcc 14, its own flags), stepped from Python."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pymunk
import pytest

from plant_fmu.model import COP, NAO_V4, NaoParams
from tests.plant_helpers import closed_loop
from tests.space_helpers import compile_replay, recording, replay

# (what happens, closed_loop arguments, a check that it happened)
SCENARIOS = {
    "rocking on the compliant ankle after a 12 N push": (
        dict(seconds=2.0, force=12.0, t_start=1.0), lambda outs: any(o["pivoting"] for o in outs)),
    "rigid-hold rocking after a 12 N push": (
        dict(seconds=2.0, force=12.0, t_start=1.0, params=NaoParams(rigid_hold=1)),
        lambda outs: any(o["pivoting"] for o in outs)),
    "a fall after a 40 N push, the trunk's box landing": (
        dict(seconds=2.0, force=40.0, t_start=0.5, stop_after_fall=False),
        lambda outs: outs[-1]["fallen"]),
    "a walk (swing feet landing), NAO V4 set, stance_mode cop": (
        dict(seconds=3.0, n_steps=3, params=NaoParams(**{**NAO_V4, "stance_mode": COP})),
        lambda outs: len({o["left_foot_x_actual"] for o in outs}) > 100),
}


@pytest.fixture(scope="module")
def exe(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """tests/c/space_replay.c on nao_space.c and Munk2D."""
    return compile_replay(tmp_path_factory.mktemp("munk2d") / "space_replay")


def test_the_pin_is_the_pymunk_whose_engine_is_vendored() -> None:
    assert pymunk.version == "7.4.0"
    text = (Path(__file__).parents[1] / "src" / "plant_fmu" / "munk2d" / "README.md").read_text()
    assert "pymunk 7.4.0" in text


@pytest.mark.slow  # compiling Munk2D takes 5-20 s on 2 shared cores, each run 1-8 s
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_munk2d_steps_the_plants_space_as_pymunk_bit_for_bit(scenario: str, exe: Path,
                                                              tmp_path: Path) -> None:
    arguments, happened = SCENARIOS[scenario]
    with recording() as trace:
        outs = closed_loop(**arguments)
    assert happened(outs), f"the run did not show {scenario}"
    ours, _ = replay(exe, trace, tmp_path)
    theirs = np.array(trace.states)
    assert ours.shape == theirs.shape and len(theirs) > 1000
    bad = np.argwhere(ours.view(np.uint64) != theirs.view(np.uint64))
    assert bad.size == 0, (f"substep {bad[0][0]} value {bad[0][1]}: "
                           f"{ours[tuple(bad[0])]!r} != pymunk {theirs[tuple(bad[0])]!r}")
    # the run moved: the trunk left its initial state
    assert np.ptp(theirs[:, 1]) > 1e-3


@pytest.mark.slow
def test_the_windows_build_under_wine_agrees_with_pymunk(tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """Munk2D cross-compiled by zig for x86_64-windows-gnu (the Windows edition's compiler
    and flags), run under Wine, against pymunk on Linux: the maths libraries differ in the
    last bit (measured: bit for bit over the walk, within 1e-13 after a pivot and a fall)."""
    if shutil.which("wine") is None:
        pytest.skip("Wine is not installed: the Windows build is not run")
    exe = compile_replay(tmp_path / "space_replay.exe", target="x86_64-windows-gnu")
    monkeypatch.setenv("WINEDEBUG", "-all")
    for name in ("rocking on the compliant ankle after a 12 N push",
                 "a fall after a 40 N push, the trunk's box landing"):
        arguments, _ = SCENARIOS[name]
        with recording() as trace:
            closed_loop(**arguments)
        ours, _ = replay(exe, trace, tmp_path, runner=("wine",))
        theirs = np.array(trace.states)
        assert ours.shape == theirs.shape
        assert float(np.max(np.abs(ours - theirs))) <= 1e-9, name


@pytest.mark.slow
def test_munk2d_cross_compiles_for_apple_silicon(tmp_path: Path) -> None:
    """The target where -ffp-contract=off matters most (AArch64 has fused multiply-add) and
    CP_USE_CGTYPES=0 is needed (no Apple SDK here): it compiles and links into a Mach-O arm64
    executable. (No macOS host runs it.)"""
    from tests.test_platforms import binary_kind

    exe = compile_replay(tmp_path / "space_replay", target="aarch64-macos")
    kind = binary_kind(exe.read_bytes())
    assert kind[:2] == ("Mach-O", 0x0100000C)
