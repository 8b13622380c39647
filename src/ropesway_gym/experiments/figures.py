"""One style for every figure the package and its scripts draw (matplotlib, the ``baselines`` and ``bench`` extras):
:func:`pyplot` gives ``matplotlib.pyplot`` on the Agg backend with :data:`STYLE` applied, and
:func:`legend_below` puts a figure's legend under its axes, where it covers no data."""

from __future__ import annotations

from typing import Any

#: The rcParams of every figure: small type that stays readable when a page scales the figure to its width, a light
#: grid, no top or right spines, legends without frames.
STYLE: dict[str, Any] = {
    "figure.dpi": 110, "savefig.dpi": 110, "savefig.bbox": "tight", "font.size": 9, "axes.titlesize": 9,
    "axes.labelsize": 9, "xtick.labelsize": 8, "ytick.labelsize": 8, "legend.fontsize": 8, "axes.grid": True,
    "grid.alpha": 0.3, "axes.spines.top": False, "axes.spines.right": False, "legend.frameon": False,
}  # fmt: skip


def apply_style() -> None:
    """:data:`STYLE` into matplotlib's rcParams (for a script that imports pyplot itself)."""
    import matplotlib

    rc: Any = matplotlib.rcParams
    rc.update(STYLE)


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed), :data:`STYLE` applied."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    apply_style()
    return plt


def legend_below(fig: Any, axes: Any, ncol: int = 4) -> None:
    """One legend for ``fig``, under its axes (the labelled artists of ``axes``, each label once)."""
    seen: dict[str, Any] = {}
    for ax in axes if isinstance(axes, (list, tuple)) else getattr(axes, "flat", [axes]):
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, h)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=ncol)


def legend_under(ax: Any, ncol: int = 2) -> None:
    """``ax``'s legend under it, below its x-axis label (for a figure whose panels each have their own)."""
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=ncol)
