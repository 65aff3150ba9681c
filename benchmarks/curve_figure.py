"""The two-panel learning-curve figure of the ``plot_*_curves.py`` scripts: success on the left,
joint error on the right, against the training process's CPU minutes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

X_LABEL = "training process CPU time [min]"


def two_panels() -> tuple[Any, Any, Any]:
    """A headless figure and its (success, joint error) axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_s, ax_j) = plt.subplots(1, 2, figsize=(10, 3.8))
    return fig, ax_s, ax_j


def finish(fig: Any, axes: tuple[Any, ...], out: Path, *, shared_legend: bool = False) -> None:
    """Grids and legends on ``axes``, then the PNG at ``out``.

    ``shared_legend``: one legend, right of the last axes, for figures with more lines than a
    legend inside the axes leaves room for (it would hide the curves it names).
    """
    for ax in axes:
        ax.grid(alpha=0.3)
        if not shared_legend:
            ax.legend(fontsize=8)
    if shared_legend:
        axes[-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
