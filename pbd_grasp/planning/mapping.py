"""Human grasp -> BarrettHand grasp plan (paper section 2.1, Fig. 1): the one grasp-scheme type and the
one parser of its data file.

`config/grasp_mapping.yaml` holds the execution scheme of each of the three Barrett grasps
(`barrett_schemes`), the scheme of each of the ten human grasp types of Cutkosky's taxonomy
(`human_grasps`, usually one of the three) and a default approach per (object, Barrett grasp). A
`GraspScheme` says how the hand executes a grasp (preshape, strategy, retractions, force set-point,
gains, duration); a `PlannedGrasp` is one scheme applied to one object from one approach: what
hand_sim, the controller and the offline sweeps execute (the plain form of pbd_grasp_msgs/GraspPlan).
The approach comes from the grasp-experience database (`pbd_grasp.planning.experience.best_approach`, paper
section 4.2) when it holds a learned grasp, otherwise from the table's default.
Units: angles [rad], lengths [m], forces [N], durations [s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import yaml

from pbd_grasp.control.law import PAPER_FORCE_N
from pbd_grasp.glove.hand_model import GRASP_TYPES
from pbd_grasp.infra.resources import config_path
from pbd_grasp.robot import limits
from pbd_grasp.vocabulary import BARRETT_GRASPS, OBJECTS, PRECISION, STRATEGIES, TICK_S, Approach, TablePose, require

APPROACH_DEFAULT = "default"
APPROACH_EXPERIENCE = "experience_db"
APPROACH_COMMAND_LINE = "command_line"
# (object_name, barrett_grasp) -> (approach, quality, total retraction [m]) or None: an
# experience-database lookup.
ExperienceLookup = Callable[[str, str], "tuple[Approach, float, float] | None"]


def _four(name: str, values) -> tuple[float, float, float, float]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 4 numbers (spread, f1, f2, f3), got {values!r}") from None
    if len(out) != 4 or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be 4 finite numbers (spread, f1, f2, f3), got {values!r}")
    return out


@dataclass(frozen=True)
class GraspScheme:
    """How the BarrettHand executes a grasp (paper Fig. 1: preshape, approach strategy, controller).

    preshape_rad: (4,) initial spread, f1, f2, f3 proximal [rad]; strategy: power (close at contact)
    or precision (retract `retractions` x `retraction_distance_m` [m] first); force_setpoint_n:
    grasp force [N], 0 = the controller's default; gains: (4,) diagonal of D, all 0 = the controller's
    configured gains; duration_s: controlled time [s] of simulated time.

    Raises ValueError naming the field when a value is out of its bounds (pbd_grasp.robot.limits).
    """

    barrett_grasp: str
    strategy: str
    preshape_rad: tuple[float, float, float, float]
    retractions: int = 0
    retraction_distance_m: float = 0.0
    force_setpoint_n: float = PAPER_FORCE_N
    gains: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    duration_s: float = 5.0

    def __post_init__(self) -> None:
        require(self.barrett_grasp, BARRETT_GRASPS, "barrett_grasp")
        require(self.strategy, STRATEGIES, "strategy")
        object.__setattr__(self, "preshape_rad", limits.preshape("preshape_rad", _four("preshape_rad",
                                                                                         self.preshape_rad)))
        object.__setattr__(self, "gains", limits.gains("gains", _four("gains", self.gains)))
        if isinstance(self.retractions, bool) or int(self.retractions) != self.retractions:
            raise ValueError(f"retractions must be a whole count, got {self.retractions!r}")
        object.__setattr__(self, "retractions", int(limits.bounded("retractions", self.retractions, 0,
                                                                   limits.MAX_RETRACTIONS)))
        object.__setattr__(self, "retraction_distance_m", limits.bounded(
            "retraction_distance_m", self.retraction_distance_m, 0.0, limits.MAX_RETRACTION_M))
        object.__setattr__(self, "force_setpoint_n", limits.bounded(
            "force_setpoint_n", self.force_setpoint_n, 0.0, limits.MAX_FORCE_SETPOINT_N))
        object.__setattr__(self, "duration_s", limits.bounded(
            "duration_s", self.duration_s, TICK_S, limits.MAX_EPISODE_S))


@dataclass(frozen=True)
class PlannedGrasp:
    """One grasp to execute: a scheme on one object from one approach.

    object_pose: the pose the approach is planned for (the believed pose; pose errors enter here),
    None = the object's true pose (offline runs without a pose error); approach: in the object's
    frame; human_grasp: the recognized human grasp ('' when planned without one); approach_source:
    'experience_db', 'default' or 'command_line'; expected_quality: the database's quality of the
    approach (0 otherwise).
    """

    scheme: GraspScheme
    object_name: str
    approach: Approach
    object_pose: TablePose | None = None
    human_grasp: str = ""
    approach_source: str = APPROACH_DEFAULT
    expected_quality: float = 0.0

    def __post_init__(self) -> None:
        require(self.object_name, OBJECTS, "object")
        limits.approach(self.approach)
        if self.object_pose is not None:
            limits.table_pose(f"pose of {self.object_name}", self.object_pose)

    def with_retraction(self, total_m: float) -> PlannedGrasp:
        """The same plan retracting once by `total_m` [m] after contact (0: not at all)."""
        retractions = 1 if total_m > 0 else 0
        return replace(self, scheme=replace(self.scheme, retractions=retractions,
                                            retraction_distance_m=total_m if retractions else 0.0))


def _scheme(entry, where: str) -> GraspScheme:
    """A GraspScheme from one YAML entry (ValueError naming `where` and the field)."""
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: expected a mapping of scheme fields, got {entry!r}")
    fields = ("barrett_grasp", "strategy", "preshape_rad", "retractions", "retraction_distance_m",
              "force_setpoint_n", "gains", "duration_s")
    missing = [f for f in fields if f not in entry]
    if missing:
        raise ValueError(f"{where} lacks {missing}")
    try:
        scheme = GraspScheme(**{f: entry[f] for f in fields})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    if scheme.strategy == PRECISION and (scheme.retractions < 1 or scheme.retraction_distance_m <= 0):
        raise ValueError(f"{where}: a precision grasp needs retractions >= 1 and retraction_distance_m > 0")
    return scheme


def _approach(entry, where: str) -> Approach:
    try:
        return limits.approach(Approach(**{k: float(entry[k]) for k in ("theta", "phi", "psi", "standoff")}))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{where}: approach needs finite theta, phi, psi and a standoff in range ({exc})") from None


class GraspMapping:
    """The loaded table: the schemes of the Barrett and human grasps and the default approaches."""

    def __init__(self, barrett_schemes: dict[str, GraspScheme], schemes: dict[str, GraspScheme],
                 cutkosky: dict[str, int], defaults: dict[tuple[str, str], Approach]):
        self.barrett_schemes = barrett_schemes
        self.schemes = schemes
        self.cutkosky = cutkosky
        self.defaults = defaults

    @classmethod
    def load(cls, path: str | Path | None = None) -> GraspMapping:
        """Read config/grasp_mapping.yaml (or `path`). Raises ValueError naming what is wrong or
        missing: every Barrett grasp's scheme, every one of the ten human grasps and every (object,
        Barrett grasp) default approach."""
        path = Path(path) if path else config_path("grasp_mapping")
        try:
            with open(path, encoding="utf-8") as stream:
                doc = yaml.safe_load(stream) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f"cannot read the grasp mapping {path}: {exc}") from None
        if not isinstance(doc, dict):
            raise ValueError(f"{path}: expected a mapping at the top level")
        table = doc.get("barrett_schemes") or {}
        missing = [g for g in BARRETT_GRASPS if g not in table]
        if missing:
            raise ValueError(f"{path}: barrett_schemes missing {missing}")
        barrett = {}
        for name in BARRETT_GRASPS:
            barrett[name] = _scheme(table[name], f"{path}: barrett_schemes.{name}")
            if barrett[name].barrett_grasp != name:
                raise ValueError(f"{path}: barrett_schemes.{name} says barrett_grasp "
                                 f"{barrett[name].barrett_grasp!r}")
        grasps = doc.get("human_grasps") or {}
        missing = [g for g in GRASP_TYPES if g not in grasps]
        unknown = [g for g in grasps if g not in GRASP_TYPES]
        if missing or unknown:
            raise ValueError(f"{path}: human_grasps missing {missing}, unknown {unknown}")
        schemes, cutkosky = {}, {}
        for name in GRASP_TYPES:
            where = f"{path}: human grasp {name!r}"
            schemes[name] = _scheme(grasps[name], where)
            number = grasps[name].get("cutkosky_number")
            if number != GRASP_TYPES[name]:
                raise ValueError(f"{where}: cutkosky_number {number} (Cutkosky: {GRASP_TYPES[name]})")
            cutkosky[name] = number
        approaches = doc.get("default_approaches") or {}
        defaults = {}
        for obj in OBJECTS:
            for grasp in BARRETT_GRASPS:
                entry = (approaches.get(obj) or {}).get(grasp)
                if entry is None:
                    raise ValueError(f"{path}: default_approaches lacks {obj}.{grasp}")
                defaults[(obj, grasp)] = _approach(entry, f"{path}: default_approaches.{obj}.{grasp}")
        return cls(barrett, schemes, cutkosky, defaults)

    def scheme(self, human_grasp: str) -> GraspScheme:
        """The scheme of `human_grasp`. Raises ValueError naming the known grasp types."""
        return self.schemes[require(human_grasp, tuple(self.schemes), "human grasp")]

    def barrett_scheme(self, barrett_grasp: str) -> GraspScheme:
        """The scheme of a Barrett grasp (what the sweeps learn and `pbd-grasp grasp` runs)."""
        return self.barrett_schemes[require(barrett_grasp, BARRETT_GRASPS, "Barrett grasp")]

    def grasp_for_cutkosky(self, number: int) -> str:
        """The human grasp with Cutkosky number `number`. Raises ValueError if none of the ten."""
        for name, n in self.cutkosky.items():
            if n == number:
                return name
        raise ValueError(f"no human grasp with Cutkosky number {number}; known {sorted(self.cutkosky.values())}")

    def plan(self, human_grasp: str, object_name: str, object_pose: TablePose,
             lookup: ExperienceLookup | None = None) -> PlannedGrasp:
        """Plan `human_grasp` on `object_name` at `object_pose`; the approach from `lookup` (the
        experience database) when it returns one, else the table's default. A learned precision
        grasp retracts as far as the learned one did (a whole number of the scheme's d).

        Raises ValueError for an unknown grasp or object or a pose off the table.
        """
        scheme = self.scheme(human_grasp)
        require(object_name, OBJECTS, "object")
        limits.table_pose(f"pose of {object_name}", object_pose)
        found = lookup(object_name, scheme.barrett_grasp) if lookup else None
        if found is None:
            return PlannedGrasp(scheme, object_name, self.defaults[(object_name, scheme.barrett_grasp)],
                                object_pose, human_grasp, APPROACH_DEFAULT, 0.0)
        approach, quality, retraction_m = found
        if scheme.strategy == PRECISION and retraction_m > 0:
            scheme = replace(scheme, retractions=max(1, round(retraction_m / scheme.retraction_distance_m)))
        return PlannedGrasp(scheme, object_name, approach, object_pose, human_grasp, APPROACH_EXPERIENCE,
                            float(quality))


def experience_lookup(db_path: str | Path | None = None, robust: bool = False,
                      variant: str | None = None) -> ExperienceLookup:
    """A lookup into the grasp-experience database at `db_path` (default: the configured one).

    Returns None for a pair without a learned force-closure grasp (or no database file yet).
    """
    from pbd_grasp.planning import experience

    path = Path(db_path) if db_path else experience.default_db_path()

    def lookup(object_name: str, barrett_grasp: str):
        best = experience.best_approach(path, object_name, barrett_grasp, variant=variant, robust=robust)
        if best is None:
            return None
        return (Approach(best["theta"], best["phi"], best["psi"], best["standoff"]),
                float(best["quality"]), float(best["retraction"]))

    return lookup
