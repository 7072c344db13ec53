"""Quick-look plot of a run's results (matplotlib), one axis per component."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def plot_results(data: np.ndarray, path: str | Path, names: Sequence[str] | None = None) -> None:
    """Save a PNG/SVG of the named columns (default: every scalar output), grouped by
    component, against time in s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = list(names) if names else [n for n in data.dtype.names[1:] if "[" not in n]
    groups: dict[str, list[str]] = {}
    for n in columns:
        groups.setdefault(n.split(".")[0], []).append(n)
    fig, axes = plt.subplots(len(groups), 1, sharex=True, squeeze=False,
                             figsize=(9, 1.9 * len(groups) + 0.6))
    for ax, (comp, cols) in zip(axes[:, 0], groups.items(), strict=True):
        for n in cols:
            ax.plot(data["time"], data[n].astype(float), label=n.split(".", 1)[1])
        ax.set_ylabel(comp)
        ax.legend(fontsize=7, loc="upper left", ncol=3)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
