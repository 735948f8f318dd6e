"""Live segmentation of the glove stream into demonstrations and their hold (grasp) phase.

Only amplitudes and sample order are used, never durations or stamps, so a stream replayed at any
speed (or re-stamped) segments identically. Activation a = RMS over the 16 hand sensors of the
reading minus the resting-hand baseline [rad].

  idle:   the baseline is the median of the older half of the last `baseline_window` samples;
          a > on_threshold starts a demonstration (the baseline is frozen);
  active: every sample is kept; `end_samples` consecutive samples with a < off_threshold end it;
  end:    hold phase = the longest run of samples with a >= hold_fraction x (95th percentile of a);
          its samples give the features (`pbd_grasp.grasp_recognition.features.hold_features`).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from pbd_grasp.glove.hand_model import HAND_SENSORS, N_SENSORS
from pbd_grasp.grasp_recognition.features import hold_features
from pbd_grasp.infra.streams import StampGuard


class SegmentationError(ValueError):
    """A demonstration ended but no usable grasp phase was found (the message says why)."""


@dataclass(frozen=True)
class SegmenterConfig:
    """on_threshold_rad / off_threshold_rad: activation to start / end a demonstration [rad];
    hold_fraction [1]; baseline_window, end_samples, min_hold_samples, max_active_samples [samples]."""

    on_threshold_rad: float
    off_threshold_rad: float
    hold_fraction: float
    baseline_window: int
    end_samples: int
    min_hold_samples: int
    max_active_samples: int

    def __post_init__(self):
        if not 0.0 < self.off_threshold_rad < self.on_threshold_rad:
            raise ValueError("segmenter thresholds need 0 < off_threshold < on_threshold, got "
                             f"{self.off_threshold_rad} and {self.on_threshold_rad} rad")
        if not 0.0 < self.hold_fraction < 1.0:
            raise ValueError(f"hold_fraction must be in (0, 1), got {self.hold_fraction}")
        if min(self.baseline_window, self.end_samples, self.min_hold_samples) < 1 \
                or self.baseline_window < 10 or self.max_active_samples <= self.min_hold_samples:
            raise ValueError("segmenter sample counts must be positive, baseline_window >= 10 and "
                             "max_active_samples > min_hold_samples")

    @classmethod
    def from_params(cls, params: dict) -> "SegmenterConfig":
        """From config/grasp_classifier.yaml's `segmentation.*` (thresholds there in degrees)."""
        p = params.get("segmentation", params)
        return cls(on_threshold_rad=np.deg2rad(float(p["on_threshold_deg"])),
                   off_threshold_rad=np.deg2rad(float(p["off_threshold_deg"])),
                   hold_fraction=float(p["hold_fraction"]), baseline_window=int(p["baseline_window"]),
                   end_samples=int(p["end_samples"]), min_hold_samples=int(p["min_hold_samples"]),
                   max_active_samples=int(p["max_active_samples"]))

    @classmethod
    def default(cls) -> "SegmenterConfig":
        """The defaults of node grasp_classifier's `segmentation.*` parameters."""
        from pbd_grasp.parameters import schema_of, section

        return cls.from_params(section(schema_of("grasp_classifier").defaults(), "segmentation"))


@dataclass(frozen=True)
class Segment:
    """One segmented demonstration. Stamps [s] are those of the stream.

    start_s / end_s: first and last sample of the demonstration; grasp_start_s / grasp_end_s: of the
    hold phase; features: (37,); n_samples / n_hold: sample counts.
    """

    start_s: float
    end_s: float
    grasp_start_s: float
    grasp_end_s: float
    features: np.ndarray
    n_samples: int
    n_hold: int


class GraspSegmenter:
    """Feed samples in stream order with `push`; it returns a Segment when a demonstration ends.

    max_stamp_jump_s: a sample stamped before the previous one or more than this after it is dropped
    (pbd_grasp.infra.streams.StampGuard: it does not become the reference).
    """

    def __init__(self, config: SegmenterConfig | None = None, max_stamp_jump_s: float = 10.0):
        self.config = config or SegmenterConfig.default()
        self.stamps = StampGuard(max_stamp_jump_s)
        self.reset()

    def reset(self) -> None:
        """Forget any demonstration in progress and the baseline (stamp order is kept)."""
        self._idle = deque(maxlen=self.config.baseline_window)
        self._baseline: np.ndarray | None = None
        self._stamps: list[float] = []
        self._joints: list[np.ndarray] = []
        self._quats: list[np.ndarray] = []
        self._activation: list[float] = []
        self._quiet = 0

    @property
    def active(self) -> bool:
        """True while a demonstration is in progress."""
        return self._baseline is not None

    def push(self, stamp_s: float, joint_rad: np.ndarray, quat_xyzw: np.ndarray) -> Segment | None:
        """Add one sample: stamp [s], (18,) glove reading [rad] (checked, SENSOR_NAMES order), (4,) wrist
        orientation. Returns the Segment when this sample ends a demonstration, else None.

        Raises ValueError for a stamp out of line (the sample is ignored, see `stamps`) and
        SegmentationError when a demonstration ends without a usable hold phase (state is reset).
        A stream that restarted (consistently other stamps) starts over from rest.
        """
        if joint_rad.shape != (N_SENSORS,):
            raise ValueError(f"glove sample must have shape ({N_SENSORS},), got {joint_rad.shape}")
        rebased = self.stamps.rebased
        why = self.stamps.check(stamp_s)
        if why:
            raise ValueError(f"glove {why}")
        if self.stamps.rebased != rebased:
            self.reset()
        if self._baseline is None:
            return self._push_idle(stamp_s, joint_rad, quat_xyzw)
        return self._push_active(stamp_s, joint_rad, quat_xyzw)

    def _activation_of(self, joint_rad: np.ndarray, baseline: np.ndarray) -> float:
        d = joint_rad[HAND_SENSORS] - baseline[HAND_SENSORS]
        return float(np.sqrt(np.mean(d * d)))

    def _push_idle(self, stamp_s, joint_rad, quat_xyzw):
        self._idle.append(joint_rad)
        if len(self._idle) < 10:
            return None
        older = np.asarray(self._idle)[: len(self._idle) // 2]
        baseline = np.median(older, axis=0)
        if self._activation_of(joint_rad, baseline) > self.config.on_threshold_rad:
            self._baseline = baseline
            self._push_active(stamp_s, joint_rad, quat_xyzw)
        return None

    def _push_active(self, stamp_s, joint_rad, quat_xyzw):
        a = self._activation_of(joint_rad, self._baseline)
        self._stamps.append(stamp_s)
        self._joints.append(joint_rad)
        self._quats.append(quat_xyzw)
        self._activation.append(a)
        self._quiet = self._quiet + 1 if a < self.config.off_threshold_rad else 0
        if len(self._stamps) > self.config.max_active_samples:
            n = len(self._stamps)
            self.reset()
            raise SegmentationError(f"demonstration longer than {n - 1} samples without the hand "
                                    "returning to rest; discarded")
        if self._quiet >= self.config.end_samples:
            try:
                return self._finish()
            finally:
                self.reset()
        return None

    def _finish(self) -> Segment:
        act = np.asarray(self._activation)
        mask = act >= self.config.hold_fraction * np.percentile(act, 95)
        start, stop = _longest_run(mask)
        if stop - start < self.config.min_hold_samples:
            raise SegmentationError(f"hold phase of {stop - start} samples is shorter than "
                                    f"{self.config.min_hold_samples}; not a grasp")
        joints = np.asarray(self._joints[start:stop])
        quats = np.asarray(self._quats[start:stop])
        if not np.all(np.isfinite(quats)):
            raise SegmentationError("no wrist tracker pose during the grasp phase")
        return Segment(start_s=self._stamps[0], end_s=self._stamps[-1],
                       grasp_start_s=self._stamps[start], grasp_end_s=self._stamps[stop - 1],
                       features=hold_features(self._baseline, joints, quats),
                       n_samples=len(self._stamps), n_hold=stop - start)


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    """(start, stop) of the longest run of True in a 1-D boolean array ((0, 0) if none)."""
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    if len(edges) == 0:
        return 0, 0
    starts, stops = edges[::2], edges[1::2]
    k = int(np.argmax(stops - starts))
    return int(starts[k]), int(stops[k])
