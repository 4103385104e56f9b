"""What every figure shares: matplotlib on the Agg backend (no screen needed), PNGs written
small (:func:`save_figure`), and shaded time spans (:func:`shade_spans`). Below the plots of
:mod:`toolkit.viz.plots` and :mod:`toolkit.viz.haptics_plots`, which both import it."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def save_figure(fig: Figure, path: Path, layout: bool = True) -> Path:
    """Write the figure as a PNG of 256 colours (a third of the bytes of a full-colour one, the
    same to the eye) and close it."""
    from PIL import Image  # noqa: PLC0415 - matplotlib's own dependency

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if layout:
        fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    with Image.open(path) as image:
        rgb = image.convert("RGB")
    reduced = rgb.quantize(256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    reduced.save(path, optimize=True)
    return path


def shade_spans(
    ax: Axes, t: np.ndarray, on: np.ndarray, label: str | None, color: str = "tab:orange"
) -> None:
    """Shade the spans of t where ``on`` holds (the label on the first span only)."""
    on = np.asarray(on, bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
    for k, (start, stop) in enumerate(zip(edges[::2], edges[1::2])):
        ax.axvspan(
            t[start],
            t[min(stop, len(t) - 1)],
            color=color,
            alpha=0.18,
            lw=0,
            label=label if k == 0 else None,
        )


__all__ = ["plt", "save_figure", "shade_spans"]
