"""The motion graph's distance histogram drawn with numpy into RGBA pixels (no plotting
library; :mod:`..common.images` makes them a Blender Image).

Bins are log-spaced, so each bin gets the same width; ticks under the axis mark powers of ten.
Grey bars count every frame-pair distance, narrower orange bars the local minima (the
transition candidates), each scaled to its own tallest bar on a square-root axis so small
counts stay visible; a red line marks the threshold.
"""

import numpy as np

#: Size of the histogram image in pixels.
WIDTH, HEIGHT = 512, 256
#: Name of the Image datablock the Build operator draws into.
IMAGE_NAME = "AugMG Graph Histogram"

_BACKGROUND = (0.13, 0.13, 0.13, 1.0)
_PLOT = (0.18, 0.18, 0.18, 1.0)
_ALL = (0.62, 0.62, 0.62, 1.0)
_MINIMA = (1.0, 0.55, 0.1, 1.0)
_THRESHOLD = (0.95, 0.15, 0.15, 1.0)
_AXIS = (0.45, 0.45, 0.45, 1.0)
_MARGIN = 8


def threshold_position(edges, threshold):
    """Where ``threshold`` falls along the bins, as a fraction of the plot width (0..1), on
    the log scale of the bin edges; None when it is not a positive finite number."""
    edges = np.asarray(edges, dtype=np.float64)
    if not (np.isfinite(threshold) and threshold > 0 and len(edges) >= 2):
        return None
    logs = np.log(np.clip(edges, 1e-300, None))
    x = np.interp(np.log(threshold), logs, np.linspace(0.0, 1.0, len(edges)))
    return float(x)


def render(edges, all_counts, minima_counts, threshold, width=WIDTH, height=HEIGHT):
    """RGBA float32 pixels (height, width, 4), top row first."""
    edges = np.asarray(edges, dtype=np.float64)
    all_counts = np.asarray(all_counts, dtype=np.float64)
    minima_counts = np.asarray(minima_counts, dtype=np.float64)
    img = np.empty((height, width, 4), dtype=np.float32)
    img[:] = _BACKGROUND
    x0, x1 = _MARGIN, width - _MARGIN
    y0, y1 = _MARGIN, height - _MARGIN  # plot rows y0..y1-1, top to bottom
    img[y0:y1, x0:x1] = _PLOT
    n = len(all_counts)
    plot_w, plot_h = x1 - x0, y1 - y0
    rows = np.arange(height)[:, None]
    if n:
        cols = np.arange(plot_w)
        bins = np.minimum((cols * n) // plot_w, n - 1)
        within = (cols * n - bins * plot_w) / plot_w  # 0..1 across the bin
        wide = plot_w >= 3 * n  # room for a 1-pixel gap between bins
        last_col = np.append(bins[1:] != bins[:-1], True)
        # Grey: the whole bin; orange: its middle half, drawn over the grey.
        for counts, color, cover in ((all_counts, _ALL, None), (minima_counts, _MINIMA, 0.25)):
            top = counts.max(initial=0.0)
            if top <= 0:
                continue
            bar = np.round(plot_h * np.sqrt(counts / top)).astype(int)
            heights = np.where(counts > 0, np.maximum(bar, 1), 0)[bins]
            mask = (rows >= y1 - heights[None, :]) & (rows < y1)
            if cover is not None:
                mask &= ((within >= cover) & (within < 1.0 - cover))[None, :]
            elif wide:
                mask &= ~last_col[None, :]
            img[:, x0:x1][mask] = color
    img[y1 - 1, x0:x1] = _AXIS
    if len(edges) >= 2 and edges[0] > 0 and np.isfinite(edges[-1]):
        for k in range(int(np.ceil(np.log10(edges[0]))), int(np.floor(np.log10(edges[-1]))) + 1):
            pos = threshold_position(edges, 10.0**k)
            x = int(round(x0 + pos * (plot_w - 1)))
            img[y1 : y1 + _MARGIN // 2, x] = _AXIS  # a tick per power of ten
    pos = threshold_position(edges, threshold)
    if pos is not None:
        x = int(round(x0 + pos * (plot_w - 1)))
        img[y0:y1, max(x - 1, x0) : min(x + 2, x1)] = _THRESHOLD
    return img
