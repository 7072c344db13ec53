"""Quick-look plot of a run's results (matplotlib), one axis per component and scale."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

SCALE_RATIO = 20.0
"""Signals of one component whose peak magnitudes differ by more than this share no axis: the
plant's normal_force (50 to 140 N) would flatten its positions and angles (under 1 m, rad)."""


def formats() -> set[str]:
    """The file suffixes matplotlib writes (png, svg, pdf, ...), without the dot."""
    from matplotlib.backend_bases import FigureCanvasBase

    return set(FigureCanvasBase.get_supported_filetypes())


def plot_problems(path: Path, names: Sequence[str], columns: Sequence[str]) -> list[str]:
    """List what is wrong with plotting `names` of `columns` to path, before a run: a format
    matplotlib does not write, a variable that is not recorded."""
    problems = []
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in formats():
        problems.append(f"--plot {path}: matplotlib writes {', '.join(sorted(formats()))}; "
                        f"not {suffix or 'a file without a suffix'}")
    problems += [f"--plot-variable {n}: not a recorded output (recorded: "
                 f"{', '.join(columns[:8])}{', ...' if len(columns) > 8 else ''})"
                 for n in names if n not in columns]
    return problems


def plot_groups(data: np.ndarray, names: Sequence[str] | None = None) -> list[list[str]]:
    """The columns plotted on each axis: by component, and within one component by scale
    (peak magnitudes within SCALE_RATIO of the group's largest share an axis)."""
    columns = list(names) if names else [n for n in data.dtype.names[1:] if "[" not in n]
    by_comp: dict[str, list[str]] = {}
    for n in columns:
        by_comp.setdefault(n.split(".")[0], []).append(n)
    groups = []
    for cols in by_comp.values():
        peak = {n: float(np.nanmax(np.abs(data[n].astype(float)), initial=0.0)) for n in cols}
        left = sorted(cols, key=lambda n: -peak[n])
        while left:
            top = peak[left[0]]
            here = [n for n in left if peak[n] * SCALE_RATIO >= top or top == 0.0]
            groups.append([n for n in cols if n in here])  # in the recorded order
            left = [n for n in left if n not in here]
    return sorted(groups, key=lambda g: columns.index(g[0]))


def plot_results(data: np.ndarray, path: str | Path, names: Sequence[str] | None = None) -> None:
    """Save a figure (its format from the suffix: PNG, SVG, PDF, ...) of the named columns
    (default: every scalar output) against time in s, one axis per component and scale
    (`plot_groups`). The file is written whole or not at all."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from orchestrator.paths import replace_whole

    groups = plot_groups(data, names)
    fig, axes = plt.subplots(len(groups), 1, sharex=True, squeeze=False,
                             figsize=(9, 1.9 * len(groups) + 0.6))
    for ax, cols in zip(axes[:, 0], groups, strict=True):
        for n in cols:
            ax.plot(data["time"], data[n].astype(float), label=n.split(".", 1)[1])
        ax.set_ylabel(cols[0].split(".")[0])
        ax.legend(fontsize=7, loc="upper left", ncol=3)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    try:
        with replace_whole(path) as tmp:
            fig.savefig(tmp, dpi=110, format=Path(path).suffix.lower().lstrip("."))
    finally:
        plt.close(fig)
