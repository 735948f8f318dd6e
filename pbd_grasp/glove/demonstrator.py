"""Demonstrator variability: who wears the glove changes what it reports.

A demonstrator is an integer id; its traits (hand size, per-sensor calibration gain and offset, rest
posture, personal style of each grasp type, speed) are drawn from a generator seeded by the id alone,
so demonstrator 3 is the same person in every run. The amplitudes come from `Variability`, the glove node's
parameters (config/glove.yaml); `Variability.scaled(s)` multiplies every spread by s (the benchmark's sweep). Traits
are drawn as unit normals times the spread, so scaling changes how far people differ, not who they are.
Values and their sources: docs/glove.md.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from pbd_grasp.glove.hand_model import GRASP_NAMES, N_SENSORS

_DEMONSTRATOR_SALT = 0x61_07E  # separates demonstrator streams from demonstration streams


@dataclass(frozen=True)
class Variability:
    """Spreads (standard deviations) of the simulated teachers; all scale with `scale`.

    hand_scale_std: hand length relative to the reference hand [1];
    gain_std: per-sensor calibration gain error [1]; offset_std_deg: per-sensor calibration offset [deg];
    noise_std_deg: white sensor noise per sample [deg]; rest_std_deg: personal rest posture [deg];
    style_std_deg: personal posture of each grasp type, per sensor [deg];
    trial_std_deg: posture change from one demonstration to the next, per sensor [deg];
    speed_log_std: log of the personal speed factor [1]; phase_log_std: log of each phase's
    duration jitter within a demonstration [1]; tilt_std_deg: personal + per-trial wrist tilt [deg];
    tracker_pos_std_m [m] and tracker_rot_std_deg [deg]: magnetic tracker noise per sample.
    """

    hand_scale_std: float
    gain_std: float
    offset_std_deg: float
    noise_std_deg: float
    rest_std_deg: float
    style_std_deg: float
    trial_std_deg: float
    speed_log_std: float
    phase_log_std: float
    tilt_std_deg: float
    tracker_pos_std_m: float
    tracker_rot_std_deg: float
    scale: float = 1.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"variability {f.name} must be a finite value >= 0, got {value!r}")

    @classmethod
    def from_params(cls, params: dict) -> "Variability":
        """From the `variability.*` entries of a parameter dict (config/glove.yaml)."""
        section = params.get("variability", params)
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n != "scale" and n not in section]
        if missing:
            raise KeyError(f"glove variability parameters missing: {missing}")
        return cls(**{n: float(section[n]) for n in names if n in section})

    @classmethod
    def default(cls) -> "Variability":
        """The documented defaults of node glove's `variability.*` parameters (docs/glove.md)."""
        from pbd_grasp.parameters import schema_of, section

        return cls.from_params(section(schema_of("glove").defaults(), "variability"))

    def scaled(self, factor: float) -> "Variability":
        """The same population with every spread multiplied by `factor` (relative to this one)."""
        return replace(self, scale=self.scale * float(factor))


@dataclass(frozen=True)
class Demonstrator:
    """One simulated teacher.

    hand_scale [1]; gain: (18,) [1]; offset_deg: (18,) [deg]; rest_dev_deg: (18,) [deg];
    style_dev_deg: grasp type -> (18,) [deg]; speed: duration multiplier [1] (> 1 = slower);
    tilt_dev_deg: grasp type -> personal wrist tilt deviation [deg].
    """

    index: int
    hand_scale: float
    gain: np.ndarray
    offset_deg: np.ndarray
    rest_dev_deg: np.ndarray
    style_dev_deg: dict
    speed: float
    tilt_dev_deg: dict


def make_demonstrator(index: int, var: Variability) -> Demonstrator:
    """The traits of demonstrator `index` (>= 0) under variability `var`; deterministic in both."""
    if int(index) != index or index < 0:
        raise ValueError(f"demonstrator must be an integer >= 0, got {index!r}")
    rng = np.random.default_rng([_DEMONSTRATOR_SALT, int(index)])
    s = var.scale
    z = rng.standard_normal
    return Demonstrator(
        index=int(index),
        hand_scale=float(np.exp(s * var.hand_scale_std * z())),
        gain=np.exp(s * var.gain_std * z(N_SENSORS)),
        offset_deg=s * var.offset_std_deg * z(N_SENSORS),
        rest_dev_deg=s * var.rest_std_deg * z(N_SENSORS),
        style_dev_deg={g: s * var.style_std_deg * z(N_SENSORS) for g in GRASP_NAMES},
        speed=float(np.exp(s * var.speed_log_std * z())),
        tilt_dev_deg={g: s * var.tilt_std_deg * z() for g in GRASP_NAMES},
    )
