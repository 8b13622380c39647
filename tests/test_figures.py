"""The figures' shared style: a legend put by ``legend_below`` lies under every axes, over no data."""

from __future__ import annotations

import numpy as np

from ropesway_gym.experiments.figures import STYLE, legend_below, pyplot


def test_legend_below_covers_no_axes() -> None:
    plt = pyplot()
    assert plt.rcParams["axes.spines.top"] is STYLE["axes.spines.top"]
    fig, axes = plt.subplots(1, 2, figsize=(6, 3))
    t = np.linspace(0, 10, 50)
    for ax in axes:
        ax.plot(t, np.sin(t), label="sin")
        ax.plot(t, np.cos(t), label="cos")
    legend_below(fig, axes, ncol=2)
    fig.canvas.draw()
    (legend,) = fig.legends
    box = legend.get_window_extent()
    assert [text.get_text() for text in legend.get_texts()] == ["sin", "cos"]  # each label once
    for ax in axes:
        assert box.y1 <= ax.get_window_extent().y0  # wholly below the axes
    plt.close(fig)
