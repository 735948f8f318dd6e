"""Parameters of node `grasp_mapper` (pbd_grasp.nodes.grasp_mapper; config/grasp_mapper.yaml)."""
from pbd_grasp.parameters import Parameter, Schema
from pbd_grasp.vocabulary import VARIANTS

PLAN_AT = ("to_pose", "from_pose")

SCHEMA = Schema("grasp_mapper", [
    Parameter("mapping_file", "", "the grasp mapping; '' = the package's config/grasp_mapping.yaml"),
    Parameter("use_experience", True, "approach from the grasp-experience database when it has one",
              dynamic=True),
    Parameter("experience_db_path", "", "SQLite file; '' = pbd_grasp.planning.experience.default_db_path()"),
    Parameter("robust_retrieval", False, "rank learned grasps by quality x robustness instead of quality",
              dynamic=True),
    Parameter("object_variant", "detailed", "object models the hand simulator uses", choices=VARIANTS,
              dynamic=True),
    Parameter("plan_at", "to_pose", "grasp the object where the demonstration left it (or took it from)",
              choices=PLAN_AT, dynamic=True),
])
