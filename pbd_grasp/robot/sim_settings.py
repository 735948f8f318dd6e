"""The simulator's settings (SimParams) as plain data, and their overrides as sweeps store them.

Light (the standard library and pbd_grasp.robot.limits; no MuJoCo): the sweeps' job keys, the
grasp-experience database and the experiments use it without loading the simulator
(pbd_grasp.sim.simulator takes SimParams from here; `pbd_grasp.sim.SimParams` is the same class).

A job's overrides (`overrides`) are the settings in which it differs from `REFERENCE`, the settings
every database row without sim_params ran with; `params_of` turns them back into SimParams. So a
changed default moves the rows made with it away from the older ones (they differ from REFERENCE),
and rows of the reference model stay valid.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import DYNAMIC

NO_SCALE = (1.0, 1.0, 1.0)


@dataclass
class SimParams:
    """Tunables of the simulator (config/hand_sim.yaml carries the same names); units [m], [N].

    arm_base_m: (3,) world position of the (virtual) arm's shoulder; reach_m: farthest the arm
    reaches from it; wrist_offset_m: where the reach is measured: this far behind the palm centre
    along the approach axis (0 = at the palm; the BarrettHand's wrist flange is 76 mm behind the palm
    surface), so an approach whose start pose the arm cannot reach is discarded_reach (the paper's
    "obviously out of reach"); gap_m: space left between hand and object after the approach;
    march_step_m: coarse step of the approach search; breakaway: the TorqueSwitch of the dynamic
    step is on; off (the default) each finger's distal joint keeps the fixed 1:3 relation to its
    proximal joint at any force, the model under the paper's controller, chosen because it reproduces
    the paper's Fig. 9 and the TorqueSwitch does not (`pbd-grasp evaluate breakaway`); the kinematic
    close breaks away as GraspIt!'s Barrett does unless kinematic_breakaway is off (`DYNAMIC_ONLY`);
    kinematic_breakaway: in the kinematic close a blocked proximal link lets its distal link close on
    (GraspIt!'s BreakAwayDOF, the default); off, a finger stops as soon as either of its links touches (the
    fixed 1:3 coupling in the kinematic close too, `KINEMATIC_ONLY`); breakaway_force_n:
    proximal-link contact force at which the TorqueSwitch releases the distal link; close_step_rad:
    coarse step of the kinematic close; contact_tolerance_m: in the kinematic close, hand and object
    surfaces closer than this count as touching (GraspIt!'s contact threshold; larger than gap_m so
    that the palm, which the approach stopped just before the object, counts as a contact as it does
    after GraspIt!'s approach);
    object_scale: (3,) factors on the grasp target's geometry along its x, y, z (its mass kept;
    `pbd_grasp.sim.scene.scale_body`: any factors for boxes, uniform ones for other shapes), for
    studies of an object's unknown dimensions.
    """

    arm_base_m: tuple[float, float, float] = limits.ARM_BASE_M
    reach_m: float = limits.REACH_M
    wrist_offset_m: float = 0.0
    gap_m: float = 0.0005
    march_step_m: float = 0.004
    breakaway: bool = False
    breakaway_force_n: float = 3.0
    kinematic_breakaway: bool = True
    close_step_rad: float = 0.035
    contact_tolerance_m: float = 0.001
    object_scale: tuple[float, float, float] = NO_SCALE

    # The settings only the dynamic step reads (a kinematic close is the same without them).
    DYNAMIC_ONLY = ("breakaway", "breakaway_force_n")
    # The settings only the kinematic close reads (a dynamic episode is the same without them).
    KINEMATIC_ONLY = ("kinematic_breakaway",)

    def __post_init__(self) -> None:
        limits.bounded("wrist_offset_m", self.wrist_offset_m, 0.0, limits.MAX_REACH_M)
        limits.positive("reach_m", self.reach_m, limits.MAX_REACH_M)
        limits.positive("breakaway_force_n", self.breakaway_force_n, limits.MAX_BREAKAWAY_FORCE_N)

    @property
    def breakaway_limit_n(self) -> float:
        """The proximal-link force that breaks away [N]: breakaway_force_n, infinite when off."""
        return self.breakaway_force_n if self.breakaway else math.inf


# The settings of every row stored without sim_params (fixed: when a default changes, pin its old value
# here): until then the TorqueSwitch was on by default.
REFERENCE = SimParams(breakaway=True)


def overrides(pairs=(), mode: str = DYNAMIC) -> tuple:
    """The settings of a job, SimParams() with `pairs` ((name, value) pairs or a dict) applied, that
    differ from REFERENCE: a sorted tuple of (name, value) pairs (lists made tuples). In kinematic mode
    the settings only the dynamic step reads (SimParams.DYNAMIC_ONLY) are left out, in dynamic mode those
    only the kinematic close reads (SimParams.KINEMATIC_ONLY): the job is the same without them.
    ValueError naming an unknown setting or a bad value."""
    params = replace(SimParams(), **dict(checked(pairs)))
    return tuple(sorted((f.name, getattr(params, f.name)) for f in fields(SimParams)
                        if getattr(params, f.name) != getattr(REFERENCE, f.name)
                        and (mode == DYNAMIC or f.name not in SimParams.DYNAMIC_ONLY)
                        and (mode != DYNAMIC or f.name not in SimParams.KINEMATIC_ONLY)))


def checked(pairs=()) -> tuple:
    """Overrides of SimParams' defaults as a sorted tuple of (name, value) pairs (lists made tuples),
    checked by building the SimParams: ValueError naming an unknown setting or a bad value."""
    given = {str(k): tuple(v) if isinstance(v, list) else v for k, v in dict(pairs).items()}
    known = {f.name for f in fields(SimParams)}
    unknown = sorted(set(given) - known)
    if unknown:
        raise ValueError(f"unknown simulator setting(s) {unknown}; SimParams has {sorted(known)}")
    replace(SimParams(), **given)
    return tuple(sorted(given.items()))


def params_of(job_overrides: tuple) -> SimParams:
    """The SimParams a job with these `overrides` runs with."""
    return replace(REFERENCE, **dict(job_overrides))
