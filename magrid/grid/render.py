"""Grid pictures for inspection and reports: substations at Grid2Op's layout, lines as segments."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def substation_positions(cls: Any, layout: dict | None) -> np.ndarray:
    """(n_sub, 2) coordinates from the dataset's ``grid_layout`` (a circle when it has none)."""
    layout = layout or {}
    names = list(cls.name_sub)
    if all(n in layout for n in names):
        return np.array([layout[n] for n in names], dtype=float)
    angle = np.linspace(0, 2 * np.pi, len(names), endpoint=False)
    return np.stack([np.cos(angle), np.sin(angle)], axis=1)


def draw_grid(
    cls: Any,
    layout: dict | None,
    ax: Any,
    node_values: np.ndarray | None = None,
    line_values: np.ndarray | None = None,
    node_label: str = "",
    cmap: str = "viridis",
    highlight_lines: np.ndarray | None = None,
    annotate: bool = True,
    value_range: tuple[float, float] | None = None,
) -> Any:
    """Draw the grid (of environment class ``cls``, positions ``layout``) on ``ax``.

    Nodes are coloured by ``node_values``, lines by ``line_values`` (e.g. rho), ``highlight_lines`` in red.
    ``value_range``: the colour scale's (low, high), so that several pictures share one scale.  Node
    labels are black on light fills and white on dark ones, so every label stays readable.
    """
    pos = substation_positions(cls, layout)
    or_sub, ex_sub = np.asarray(cls.line_or_to_subid), np.asarray(cls.line_ex_to_subid)
    line_values = np.zeros(cls.n_line) if line_values is None else np.asarray(line_values, dtype=float)
    import matplotlib

    line_cmap = matplotlib.colormaps["RdYlGn_r"]
    for line in range(cls.n_line):
        a, b = pos[or_sub[line]], pos[ex_sub[line]]
        hot = highlight_lines is not None and bool(highlight_lines[line])
        ax.plot(
            [a[0], b[0]],
            [a[1], b[1]],
            color="red" if hot else line_cmap(min(line_values[line], 1.0)),
            lw=2.5 if hot else 1.0,
            zorder=1,
        )
    values = np.zeros(cls.n_sub) if node_values is None else np.asarray(node_values, dtype=float)
    low, high = value_range if value_range is not None else (float(values.min()), float(values.max()))
    sc = ax.scatter(
        pos[:, 0], pos[:, 1], c=values, cmap=cmap, vmin=low, vmax=high, s=60, zorder=2, edgecolors="k",
        linewidths=0.5,
    )  # fmt: skip
    if annotate and cls.n_sub <= 40:
        fills = sc.cmap(sc.norm(values))
        for s, (x, y) in enumerate(pos):
            red, green, blue = fills[s][:3]
            light = 0.299 * red + 0.587 * green + 0.114 * blue > 0.5
            ax.annotate(
                str(s),
                (x, y),
                fontsize=6,
                ha="center",
                va="center",
                color="black" if light else "white",
                zorder=3,
            )
    ax.set_xticks([])
    ax.set_yticks([])
    if node_values is not None:
        ax.figure.colorbar(sc, ax=ax, label=node_label, shrink=0.8)
    return sc


def save_figure(fig: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
