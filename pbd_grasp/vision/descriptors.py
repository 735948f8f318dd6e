"""Receptive-field responses per pixel and their vocabulary (cluster labels) for RFCH.

Every pixel gets a descriptor from receptive-field responses (Ekvall & Kragic 2005): normalized
colour r = R/(R+G+B), g = G/(R+G+B), and texture responses on the log intensity (gradient
magnitude and Laplacian of Gaussian at configurable scales). Working on log intensity makes the
texture responses, like r and g, invariant to a global change of light intensity.

Descriptors are clustered by k-means; at run time a pixel's cluster label is read from a lookup
table over the quantized descriptor space (nearest centre precomputed per table cell), which is
the same labelling to within one quantization step and costs one gather per pixel.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

_EPS = 1.0  # [grey level] keeps r, g and log defined on black pixels


def receptive_field_responses(
    image: np.ndarray,
    colour_sigma_px: float,
    gradient_sigmas_px: tuple[float, ...],
    laplacian_sigmas_px: tuple[float, ...],
) -> np.ndarray:
    """Descriptors of every pixel of an (h, w, 3) float32 RGB image.

    Returns (h, w, D) float32 with D = 2 + len(gradient_sigmas_px) + len(laplacian_sigmas_px):
    [r, g, |grad log I| at each gradient sigma, LoG(log I) at each Laplacian sigma]; sigmas in
    pixels of `image`.
    """
    total = cv2.transform(image, np.ones((1, 3))) + 3.0 * _EPS  # R + G + B, faster than a sum over axis 2
    channels = [(image[..., 0] + _EPS) / total, (image[..., 1] + _EPS) / total]
    if colour_sigma_px > 0:
        channels = [cv2.GaussianBlur(c, (0, 0), colour_sigma_px) for c in channels]
    log_intensity = np.log(total)
    for sigma in gradient_sigmas_px:
        smooth = cv2.GaussianBlur(log_intensity, (0, 0), sigma)
        gx = cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=3, scale=0.125)
        gy = cv2.Sobel(smooth, cv2.CV_32F, 0, 1, ksize=3, scale=0.125)
        channels.append(cv2.magnitude(gx, gy) * sigma)  # scale-normalized
    for sigma in laplacian_sigmas_px:
        smooth = cv2.GaussianBlur(log_intensity, (0, 0), sigma)
        channels.append(cv2.Laplacian(smooth, cv2.CV_32F, ksize=3) * sigma**2)
    return np.stack(channels, axis=-1)


@dataclass
class Vocabulary:
    """N cluster centres of descriptor space and the lookup table that labels pixels.

    centres: (N, D) in standardized units ((descriptor - mean) / scale * weight);
    mean, scale, weight: (D,); lo, hi: (D,) range of the lookup table per dimension (raw units);
    levels: (D,) int cells per dimension; lut: (prod(levels),) uint8 nearest centre per cell.
    """

    centres: np.ndarray
    mean: np.ndarray
    scale: np.ndarray
    weight: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    levels: np.ndarray
    lut: np.ndarray

    @property
    def size(self) -> int:
        """Number of cluster labels N."""
        return len(self.centres)

    def standardize(self, descriptors: np.ndarray) -> np.ndarray:
        """(..., D) raw descriptors -> (..., D) the space the centres live in."""
        return (descriptors - self.mean) / self.scale * self.weight

    def nearest(self, descriptors: np.ndarray) -> np.ndarray:
        """Exact nearest-centre labels of (M, D) raw descriptors -> (M,) uint8."""
        z = self.standardize(descriptors).astype(np.float32)
        d2 = (z * z).sum(1)[:, None] - 2.0 * z @ self.centres.T + (self.centres**2).sum(1)[None, :]
        return np.argmin(d2, axis=1).astype(np.uint8)

    def labels(self, descriptors: np.ndarray) -> np.ndarray:
        """(h, w, D) raw descriptors -> (h, w) uint8 cluster labels via the lookup table."""
        span = (self.levels / (self.hi - self.lo)).astype(np.float32)
        index = np.zeros(descriptors.shape[:2], dtype=np.int64)
        for d in range(descriptors.shape[2]):
            cell = ((descriptors[..., d] - self.lo[d]) * span[d]).astype(np.int64)
            np.clip(cell, 0, self.levels[d] - 1, out=cell)
            index = index * int(self.levels[d]) + cell
        return self.lut[index]

    @classmethod
    def fit(
        cls,
        descriptors: np.ndarray,
        n_clusters: int,
        weight: np.ndarray,
        levels: np.ndarray,
        seed: int = 0,
    ) -> "Vocabulary":
        """k-means (OpenCV) of (M, D) raw training descriptors into n_clusters (<= 255) centres."""
        if not 2 <= n_clusters <= 255:
            raise ValueError(f"n_clusters must be in [2, 255], got {n_clusters}")
        if len(descriptors) < n_clusters:
            raise ValueError(f"{len(descriptors)} training descriptors for {n_clusters} clusters")
        mean = descriptors.mean(0)
        scale = descriptors.std(0) + 1e-6
        lo = np.percentile(descriptors, 0.5, axis=0)
        hi = np.percentile(descriptors, 99.5, axis=0) + 1e-6
        z = ((descriptors - mean) / scale * weight).astype(np.float32)
        cv2.setRNGSeed(seed)
        criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
        _, _, centres = cv2.kmeans(z, n_clusters, None, criteria, 3, cv2.KMEANS_PP_CENTERS)
        vocab = cls(centres, mean, scale, np.asarray(weight, float), lo, hi,
                    np.asarray(levels, np.int64), np.zeros(0, np.uint8))
        vocab.lut = vocab.build_lut()
        return vocab

    def build_lut(self) -> np.ndarray:
        """Nearest centre of every lookup-table cell centre -> (prod(levels),) uint8."""
        axes = [self.lo[d] + (np.arange(n) + 0.5) * (self.hi[d] - self.lo[d]) / n
                for d, n in enumerate(self.levels)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
        return np.concatenate([self.nearest(chunk) for chunk in np.array_split(grid, max(1, len(grid) // 65536))])
