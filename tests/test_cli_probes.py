"""The thirteen CLI cases of issue 16 (inputs that hung, lied or leaked), one test or more
each, numbered as in the issue's table; docs/robustness.md lists them."""

from __future__ import annotations

import csv
import fcntl
import json
import os
import pty
import resource
import select
import signal
import struct
import subprocess
import sys
import termios
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from orchestrator.__main__ import main as cli
from orchestrator.errors import SystemProblems
from orchestrator.metrics import push_metrics
from orchestrator.scenario import SCENARIO_DIR, load_scenario
from tests.paths import ROOT
from tests.test_bad_input import errors_of

WALK = ROOT / "fmus" / "walk_mpc.ssp"
CONTROLLERS = ROOT / "fmus" / "controllers.ssp"


def _as_at_a_terminal() -> None:
    """In the child: SIGINT as a terminal's foreground job has it. A shell's background job
    (a CI script's `&`) starts with SIGINT ignored, and Python then installs no
    KeyboardInterrupt handler."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli_process(argv: list[str], tmp: Path, **kw: object) -> subprocess.Popen:
    """python -m orchestrator ARGV in a child with its own TMPDIR."""
    if "preexec_fn" not in kw:
        kw["preexec_fn"] = _as_at_a_terminal
    return subprocess.Popen([sys.executable, "-m", "orchestrator", *argv],
                            env={**os.environ, "TMPDIR": str(tmp)}, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def wait_for_rows(path: Path, size: int, proc: subprocess.Popen, timeout: float = 120) -> None:
    """Until `path` holds more than `size` bytes (the child has started writing)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and path.stat().st_size > size:
            return
        time.sleep(0.05)
    pytest.fail(f"{path} did not grow past {size} bytes (exit {proc.poll()})")


def trial_copy(name: str, folder: Path, extra: str = "") -> Path:
    """ssp/scenarios/NAME.toml copied into folder with its paths made absolute (a user's
    copy of a trial), plus the `extra` TOML lines."""
    spec = tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text())
    lines = [f"system = {json.dumps(str((SCENARIO_DIR / spec['system']).resolve()))}",
             "parameter_sets = " + json.dumps([str((SCENARIO_DIR / p).resolve())
                                               for p in spec.get("parameter_sets", [])])]
    for key, value in spec.items():
        if key not in ("system", "parameter_sets", "set"):
            lines.append(f"{key} = {json.dumps(value)}")
    path = folder / f"my_{name}.toml"
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


# 1 ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("tolerance", ["-1", "0", "nan"])
def test_1_a_tolerance_that_is_not_positive_is_refused(tolerance: str, tmp_path: Path) -> None:
    """It used to bisect forever: run as a child with a time-out, so a hang fails."""
    proc = cli_process(["sweep", str(WALK), "--vary", "push.force=0:60:2", "--find-max",
                        "push.force", "--tolerance", tolerance, "--workers", "1"], tmp_path)
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 2 and "Traceback" not in err
    assert f"error: --tolerance {float(tolerance)}: tolerance must be > 0" in err


@pytest.mark.parametrize("scan", [["--scan", "-1", "--find-max", "push.force"],
                                  ["--scan", "3", "--scan-from", "1.5", "--find-max",
                                   "push.force"],
                                  ["--scan", "3"]])
def test_1_a_scan_without_a_count_fraction_or_find_max_is_refused(scan: list[str],
                                                                   tmp_path: Path) -> None:
    proc = cli_process(["sweep", str(WALK), "--vary", "push.force=0:60:2", *scan,
                        "--workers", "1"], tmp_path)
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 2 and "Traceback" not in err and "error: --scan" in err


def test_1_find_max_refuses_it_too() -> None:
    from orchestrator.sweep import find_max

    with pytest.raises(SystemProblems, match="tolerance must be > 0"):
        find_max(None, ("push.force", [0.0, 1.0]), [], client=None, tolerance=0.0)


# 2: in test_sweep.py (test_find_max_says_when_the_range_does_not_bracket_a_fall) ----------

# 3 ------------------------------------------------------------------------------------------

def test_3_a_push_after_the_stop_time_is_refused(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture) -> None:
    """fig7 pushes over 5..6 s (push_standing.ssv): stopping at 3 s would report no push."""
    [line] = errors_of(["scenario", "fig7", "--push-force", "8", "--stop-time", "3",
                        "--output-dir", str(tmp_path)], capsys)
    assert "fig7.toml" in line and "component push" in line
    assert "push window t_start = 5 s to 6 s" in line and "stop time 3 s" in line
    assert not (tmp_path / "fig7" / "results.csv").exists()


def test_3_a_push_cut_short_by_the_stop_time_is_a_warning(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture) -> None:
    assert cli(["scenario", "fig7", "--push-force", "3", "--stop-time", "5.5",
                "--output-dir", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "warning: " in err and "push window 5-6 s ends after the stop time 5.5 s" in err
    metrics = json.loads((tmp_path / "metrics.json").read_text())["fig7"]
    assert "only 0.5 s of the push is applied" in metrics["warnings"][0]


# 4 ------------------------------------------------------------------------------------------

LIMIT = 1_000_000  # bytes: above every file an FMU extracts, far below the run's CSV


def _limit_file_size() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


def test_4_a_full_disk_keeps_whole_rows_and_says_the_run_is_incomplete(tmp_path: Path) -> None:
    """A file-size limit (RLIMIT_FSIZE; Python ignores SIGXFSZ, so write() fails with EFBIG)
    stands in for a full disk: the same failed write(2), without root or a tmpfs."""
    out = tmp_path / "r.csv"
    proc = cli_process(["run", str(CONTROLLERS), "--stop-time", "100", "--output", str(out)],
                       tmp_path, preexec_fn=_limit_file_size)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1 and "Traceback" not in err
    assert f"{out}: could not write the results: File too large" in err
    assert "the run is incomplete" in err
    text = out.read_text()
    assert 0 < len(text) <= LIMIT and text.endswith("\n")
    rows = list(csv.reader(text.splitlines()))
    assert len(rows) > 10 and {len(r) for r in rows} == {len(rows[0])}  # whole rows only
    last = float(rows[-1][0])
    assert f"ends on a whole row at t = {last:g} s" in err
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["completed"] is False and "the run is incomplete" in meta["stop_reason"]


# 5 ------------------------------------------------------------------------------------------

# test_bad_input.py::test_ctrl_c_keeps_the_results_and_leaves_nothing_behind[SIGTERM]: a run

def test_5_sigterm_while_loading_leaves_nothing(tmp_path: Path) -> None:
    """Before the first step (here: while a sweep's cluster starts) SIGTERM unwinds too."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = cli_process(["sweep", str(WALK), "--vary", "push.force=0:1:2", "--workers", "1",
                        "--stop-time", "1", "--quiet"], tmp)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(tmp.glob("ssp-*")):  # a system is open
        time.sleep(0.005)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode in (0, 143) and "Traceback" not in err
    assert [str(p) for p in tmp.rglob("*")] == [], err


# 6 ------------------------------------------------------------------------------------------

PEAK_OF_ONE_CALL = """
import sys, tracemalloc
from orchestrator.__main__ import main
tracemalloc.start()
base = tracemalloc.get_traced_memory()[0]
code = main(sys.argv[1:])
print("peak", code, tracemalloc.get_traced_memory()[1] - base)
"""


def _peak_bytes(argv: list[str]) -> int:
    """Peak Python-traced memory (bytes, numpy buffers included) of one CLI call, in a fresh
    interpreter: in the test process every earlier test's objects would slow the traced run
    (and its collections) several times over."""
    done = subprocess.run([sys.executable, "-c", PEAK_OF_ONE_CALL, *argv], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    lines = [line.split() for line in done.stdout.splitlines() if line.startswith("peak ")]
    assert done.returncode == 0 and lines and lines[-1][1] == "0", done.stderr[-3000:]
    return int(lines[-1][2])


@pytest.mark.slow
def test_6_a_long_run_streams_its_rows_and_memory_stays_flat(tmp_path: Path) -> None:
    """30 000 steps more must not cost memory: kept in memory, each row of the controllers'
    ~136 outputs is over 1 kB (30 MB, and as much again for the returned array)."""
    out = tmp_path / "r.csv"
    short = _peak_bytes(["run", str(CONTROLLERS), "--stop-time", "10", "--output", str(out)])
    long = _peak_bytes(["run", str(CONTROLLERS), "--stop-time", "310", "--output", str(out)])
    columns = len(out.read_text().split("\n", 1)[0].split(","))
    assert columns > 100 and len(out.read_text().splitlines()) == 31_002
    assert long - short < 4_000_000, (short, long)  # 30 000 rows would be > 8·136·30 000 B


def test_6_rows_stay_in_memory_for_the_python_api() -> None:
    import orchestrator

    r = orchestrator.run(CONTROLLERS, stop_time=1.0)
    assert len(r.data) == 101 and r.data["time"][-1] == 1.0


def _stderr_on_a_terminal(argv: list[str], tmp: Path) -> str:
    """Run the CLI with its stderr on a pseudo-terminal; what it wrote there."""
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", *argv], cwd=ROOT,
                            env={**os.environ, "TMPDIR": str(tmp)},
                            stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    chunks = []
    while True:
        ready, _, _ = select.select([leader], [], [], 300)
        if not ready:
            proc.kill()
            break
        try:
            data = os.read(leader, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    proc.wait(timeout=60)
    os.close(leader)
    assert proc.returncode == 0
    return b"".join(chunks).decode(errors="replace")


@pytest.mark.slow
def test_6_a_long_run_shows_progress_on_a_terminal(tmp_path: Path) -> None:
    argv = ["run", str(WALK), "--stop-time", "150", "--output", str(tmp_path / "r.csv")]
    shown = _stderr_on_a_terminal(argv, tmp_path)
    assert "run:" in shown and "/15.0k" in shown and "step/s" in shown, shown[-500:]
    quiet = _stderr_on_a_terminal([*argv, "--quiet"], tmp_path)
    assert "run:" not in quiet and "step/s" not in quiet


# 7 ------------------------------------------------------------------------------------------

SWEEP = ["sweep", str(WALK), "--parameter-set", str(ROOT / "ssp" / "parameters" /
                                                   "push_standing.ssv"), "--workers", "2",
         "--quiet"]


def test_7_a_sweep_leaves_nothing_in_tmpdir(tmp_path: Path) -> None:
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = cli_process([*SWEEP, "--vary", "push.force=1:2:2", "--stop-time", "1",
                        "--output", str(tmp_path / "s.csv")], tmp)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "2 cases, 0 failed" in out
    assert list(tmp.iterdir()) == []


def test_7_an_interrupted_sweep_leaves_nothing_in_tmpdir(tmp_path: Path) -> None:
    """Ctrl-C at a terminal signals the whole process group: the CLI and its workers."""
    tmp, out = tmp_path / "tmp", tmp_path / "s.csv"
    tmp.mkdir()
    proc = cli_process([*SWEEP, "--vary", "push.force=0:20:60", "--stop-time", "7",
                        "--output", str(out)], tmp, start_new_session=True)
    from orchestrator.sweep import RESULT_COLUMNS

    header = ",".join(["push.force", *RESULT_COLUMNS]) + "\n"  # then at least one row
    wait_for_rows(out, len(header) + 10, proc, timeout=300)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130 and "Traceback" not in err
    with open(out, newline="") as f:
        assert 1 <= len(list(csv.DictReader(f))) < 60  # the finished cases are kept
    assert list(tmp.iterdir()) == []


# 8 ------------------------------------------------------------------------------------------

def test_8_a_port_recorded_twice_is_refused_before_any_file(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "r.csv"
    [line] = errors_of(["run", str(CONTROLLERS), "--record", "com.zmp", "--record",
                        "com.zmp", "--output", str(out)], capsys)
    assert line == "error: --record com.zmp: given twice"
    assert list(tmp_path.iterdir()) == []


# 9 ------------------------------------------------------------------------------------------

def test_9_a_misspelled_key_in_a_trial_file_is_refused(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture) -> None:
    path = trial_copy("fig7", tmp_path, "tolerence = 0.1\nloop_onn = false\n")
    lines = errors_of(["scenario", str(path), "--output-dir", str(tmp_path / "out")], capsys)
    assert len(lines) == 2
    assert lines[0].startswith(f"error: {path}: unknown key 'tolerence' (did you mean "
                               "'tolerance'?); known keys: title, system, ")
    assert f"{path}: unknown key 'loop_onn' (did you mean 'loop_on'?)" in lines[1]
    assert not (tmp_path / "out").exists()


def test_9_every_shipped_trial_uses_known_keys_only() -> None:
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        load_scenario(path)


# 10 -----------------------------------------------------------------------------------------

def test_10_push_force_keeps_its_sign_on_hand_made_data() -> None:
    t = np.arange(6) * 0.5
    force = np.array([0.0, 0.0, -5.0, -5.0, 0.0, 0.0])  # −5 N over (0.5, 1.5] s
    data = np.array(list(zip(t, np.zeros(6), np.zeros(6), force, strict=True)),
                    dtype=[("time", float), ("plant.theta", float), ("plant.fallen", float),
                           ("push.push_force", float)])
    m = push_metrics(data, 1.5)
    assert m["push_force_n"] == -5.0
    assert m["push_impulse_ns"] == pytest.approx(-5.0 * 1.0)


def test_10_a_negative_push_is_reported_negative(tmp_path: Path) -> None:
    assert cli(["scenario", "fig7", "--push-force", "-5", "--stop-time", "6.5",
                "--output-dir", str(tmp_path)]) == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())["fig7"]
    assert metrics["push_force_n"] == -5.0  # the force asked for, with its sign
    assert metrics["push_impulse_ns"] == pytest.approx(-5.0, rel=1e-9)  # 5 N for 1 s


# 11 -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["d.png", "d.pdf", "d"])
def test_11_a_diagram_is_svg_or_refused(name: str, tmp_path: Path,
                                        capsys: pytest.CaptureFixture) -> None:
    target = tmp_path / name
    [line] = errors_of(["diagram", str(ROOT / "ssp" / "walk_mpc.ssd"), "-o", str(target)],
                       capsys)
    assert line.startswith(f"error: {target}: the diagram is written as SVG only")
    assert not target.exists()
    svg = tmp_path / "d.SVG"
    assert cli(["diagram", str(ROOT / "ssp" / "walk_mpc.ssd"), "-o", str(svg)]) == 0
    assert svg.read_text().startswith("<svg ")


# 12 -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("workers", ["0", "-2"])
def test_12_zero_workers_are_refused(workers: str, capsys: pytest.CaptureFixture) -> None:
    [line] = errors_of(["sweep", str(WALK), "--vary", "push.force=0,1", "--workers", workers],
                       capsys)
    assert line == f"error: --workers {workers}: must be at least 1"


# 13 -----------------------------------------------------------------------------------------

def test_13_a_trial_file_given_by_path_runs(tmp_path: Path) -> None:
    path = trial_copy("fig5", tmp_path)
    out = tmp_path / "out"
    assert cli(["scenario", str(path), "--stop-time", "0.5", "--output-dir", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {"my_fig5"}
    rows = (out / "my_fig5" / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 51  # the header, then t = 0, 0.01, ..., 0.5


def test_13_a_missing_trial_file_is_named(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    gone = tmp_path / "gone.toml"
    [line] = errors_of(["scenario", str(gone), "--output-dir", str(tmp_path)], capsys)
    assert line == f"error: {gone}: no such file"


# --help -------------------------------------------------------------------------------------

def test_help_says_an_existing_output_is_overwritten(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit):
        cli(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "existing files are overwritten" in text
