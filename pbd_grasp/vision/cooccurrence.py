"""Co-occurrence histograms of cluster-label pairs and their sliding-window matching (RFCH).

A histogram counts pairs of pixels (p, q) with q - p one of a fixed set of offsets of length
<= the pair distance, binned by the unordered label pair {L(p), L(q)} (bin min*N + max of N*N).
Matching is the normalized histogram intersection sum_b min(h_window[b], h_model[b]) / sum h_model,
evaluated for every window on a grid of cells: per-cell histograms are summed over k x k cells
through an integral image, so all windows cost one pass over the image plus one gather per model.
"""
from __future__ import annotations

import numpy as np


def pair_offsets(distance_px: float, directions: int) -> np.ndarray:
    """Offsets (dy, dx) [px] of the counted pairs: `directions` angles over the half circle at
    radii distance/2 and distance (the other half circle is the same unordered pairs).

    Returns (M, 2) int, unique, none zero, dy >= 0.
    """
    if distance_px < 1 or directions < 1:
        raise ValueError(f"pair distance {distance_px} px and {directions} directions must be >= 1")
    out = set()
    for radius in (0.5 * distance_px, float(distance_px)):
        for angle in np.arange(directions) * np.pi / directions:
            dy, dx = int(round(radius * np.sin(angle))), int(round(radius * np.cos(angle)))
            if dy < 0 or (dy == 0 and dx < 0):
                dy, dx = -dy, -dx
            if (dy, dx) != (0, 0):
                out.add((dy, dx))
    return np.array(sorted(out), dtype=np.int64)


def _masked_pairs(labels: np.ndarray, mask: np.ndarray, offset: np.ndarray, n_labels: int):
    """All pairs at one offset with both pixels in mask (the first pixel p, the second p + offset).

    labels: (h, w) uint8; mask: (h, w) bool. Returns (bins (M,) int64 in [0, n_labels**2),
    rows (M,), cols (M,) int64 of the first pixels).
    """
    h, w = labels.shape
    dy, dx = int(offset[0]), int(offset[1])
    rows, cols = np.nonzero(mask[:h - dy, max(0, -dx):w - max(0, dx)])
    cols += max(0, -dx)
    keep = mask[rows + dy, cols + dx]
    rows, cols = rows[keep], cols[keep]
    a = labels[rows, cols].astype(np.int64)
    b = labels[rows + dy, cols + dx].astype(np.int64)
    return np.minimum(a, b) * n_labels + np.maximum(a, b), rows, cols


def histogram(labels: np.ndarray, mask: np.ndarray, offsets: np.ndarray, n_labels: int) -> np.ndarray:
    """Co-occurrence histogram of the pairs with both pixels in `mask`.

    labels: (h, w) uint8; mask: (h, w) bool. Returns (n_labels**2,) float64 pair counts.
    """
    counts = np.zeros(n_labels * n_labels)
    for offset in offsets:
        counts += np.bincount(_masked_pairs(labels, mask, offset, n_labels)[0], minlength=n_labels * n_labels)
    return counts


def cell_integral(
    labels: np.ndarray, mask: np.ndarray, offsets: np.ndarray, n_labels: int, cell_px: int, bin_map: np.ndarray
) -> np.ndarray:
    """Integral image over cells of the per-cell pair histograms (pair assigned to its first pixel)
    of the pairs with both pixels in mask (the foreground: table pixels carry no object pairs).

    labels: (h, w) uint8; mask: (h, w) bool; bin_map: (n_labels**2,) int, compact bin index or -1
    for bins no model uses. Returns (Hc + 1, Wc + 1, B) float32 with Hc = h // cell_px,
    Wc = w // cell_px, B = bin_map.max() + 1; entry [i, j] sums the cells above and left of cell (i, j).

    The foreground pixels are listed once and every offset looks up its second pixels in a copy of
    labels and mask padded by the longest offset (outside: not foreground), so the pairs are those
    of _masked_pairs without a pass over the image per offset.
    """
    h, w = labels.shape
    hc, wc = h // cell_px, w // cell_px
    n_bins = int(bin_map.max()) + 1
    pad = int(np.abs(offsets).max()) if len(offsets) else 0
    padded_w = w + 2 * pad
    padded_mask = np.zeros((h + 2 * pad, padded_w), bool)
    padded_mask[pad:pad + h, pad:pad + w] = mask
    padded_labels = np.zeros(padded_mask.shape, np.intp)
    padded_labels[pad:pad + h, pad:pad + w] = labels
    rows, cols = np.nonzero(mask)
    first = (rows + pad) * padded_w + cols + pad  # flat indices into the padded arrays
    # per pair of labels (a, b) the compact bin of {a, b}, n_bins for a bin no model uses (dropped below)
    low, high = np.minimum.outer(np.arange(n_labels), np.arange(n_labels)), \
        np.maximum.outer(np.arange(n_labels), np.arange(n_labels))
    pair_bin = np.where(bin_map >= 0, bin_map, n_bins)[(low * n_labels + high).ravel()]
    first_bin = padded_labels.ravel()[first] * n_labels
    cells = (np.minimum(rows // cell_px, hc - 1) * wc + np.minimum(cols // cell_px, wc - 1)) * (n_bins + 1)
    flat_labels, flat_mask = padded_labels.ravel(), padded_mask.ravel()
    keys = []
    for dy, dx in offsets:
        second = first + (int(dy) * padded_w + int(dx))
        both = flat_mask[second]
        keys.append(cells[both] + pair_bin[first_bin[both] + flat_labels[second[both]]])
    counts = np.bincount(np.concatenate(keys) if keys else np.zeros(0, np.intp),
                         minlength=hc * wc * (n_bins + 1)).reshape(hc, wc, n_bins + 1)[..., :n_bins]
    # running sums row by row, then column by column: whole rows of cells at once are faster than
    # np.cumsum along an outer axis, and exact either way (integer counts far below 2**24)
    integral = np.zeros((hc + 1, wc + 1, n_bins), np.float32)
    integral[1:, 1:] = counts
    for i in range(1, hc + 1):
        integral[i] += integral[i - 1]
    for j in range(1, wc + 1):
        integral[:, j] += integral[:, j - 1]
    return integral


def window_intersection(
    integral: np.ndarray, window_cells: int, model_bins: np.ndarray, model_counts: np.ndarray
) -> np.ndarray:
    """Normalized histogram intersection of every window of k x k cells with one model.

    integral: (Hc + 1, Wc + 1, B) from cell_integral; model_bins: (n,) compact bins the model uses;
    model_counts: (n,) its pair counts there. Returns the vote map (Hc - k + 1, Wc - k + 1) in
    [0, 1], indexed by the window's top-left cell.
    """
    k = window_cells
    sub = integral[:, :, model_bins]
    window = sub[k:, k:] - sub[:-k, k:] - sub[k:, :-k] + sub[:-k, :-k]
    return np.minimum(window, model_counts).sum(axis=2) / model_counts.sum()
