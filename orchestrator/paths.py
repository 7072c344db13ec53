"""Output files checked before anything runs, and written whole or not at all.

Every command names its outputs (results CSV, its JSON sidecar, plot, animation, table,
diagram, archive) and its inputs (system, parameter sets, FMUs, CSVs). `output_problems`
refuses, before the first step, an output that is not a regular file (a folder, /dev/full, a
FIFO), one under a path component that is a file, and two paths that are the same file: an
output equal to an input or to another output would overwrite it. `replace_whole` writes a
file under a temporary name in its folder and renames it into place, so that a failed write
(full disk, an interrupt) leaves no truncated file and keeps an earlier one.

Examples
--------
>>> from pathlib import Path
>>> output_problems([("--output", Path("r.json")), ("its sidecar", Path("r.json"))], [])
['--output r.json and its sidecar r.json are the same file']
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

__all__ = ["output_problems", "replace_whole", "same_file"]


def _key(path: Path) -> str:
    """The path as the file system resolves it (symbolic links followed)."""
    return os.path.realpath(path)


def same_file(a: str | Path, b: str | Path) -> bool:
    """True when a and b name the same file (also through links or as '..' paths)."""
    a, b = Path(a), Path(b)
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return _key(a) == _key(b)


def _where_problem(label: str, path: Path) -> str | None:
    """Why path cannot be written as a regular file, or None."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        mode = None
    except NotADirectoryError:
        mode = None
    except OSError as e:
        return f"{label} {path}: {e.strerror}"
    if mode is not None and not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file (a device, FIFO or socket)"
        return f"{label} {path}: is {kind}; give the path of a file to write"
    for parent in Path(os.path.abspath(path)).parents:
        if parent.exists():
            if not parent.is_dir():
                return f"{label} {path}: {parent} is a file, not a folder"
            break
    return None


Named = Iterable[tuple[str, "str | Path | None"]]


def output_problems(outputs: Named, inputs: Named) -> list[str]:
    """List what is wrong with the outputs a command is about to write.

    Parameters
    ----------
    outputs : iterable of (str, Path or None)
        The files to write, each with what it is ("--output", "its sidecar", "--plot"); None
        is skipped.
    inputs : iterable of (str, Path or None)
        The files read, each with what it is ("the system", "--parameter-set"); None is
        skipped.

    Returns
    -------
    list of str
        One line per problem: an output that is not a regular file or sits under a file,
        and every output that is the same file as an input or as an earlier output.
    """
    problems = []
    inputs = list(inputs)
    seen: list[tuple[str, Path]] = []
    for label, path in outputs:
        if path is None:
            continue
        path = Path(path)
        why = _where_problem(label, path)
        if why and not any(why.endswith(p.split(": ", 1)[-1]) and "is a file, not" in p
                           for p in problems):  # one line per folder that is a file
            problems.append(why)
        for other_label, other in seen:
            if same_file(path, other):
                problems.append(f"{other_label} {other} and {label} {path} are the same file")
        for in_label, src in inputs:
            if src is not None and same_file(path, src):
                problems.append(f"{label} {path} would overwrite {in_label} {src}")
        seen.append((label, path))
    return problems


@contextlib.contextmanager
def replace_whole(path: str | Path) -> Iterator[Path]:
    """Give a temporary path beside `path`; on success it replaces `path`, else it is removed.

    The temporary file keeps the suffix of `path` (writers that choose a format by suffix
    choose the same). The folder is created if needed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
