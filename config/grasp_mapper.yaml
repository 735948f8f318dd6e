# Human-to-Barrett grasp mapping (node `grasp_mapper`, pbd_grasp.planning.mapping). The table itself is
# config/grasp_mapping.yaml.
/**/grasp_mapper:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    mapping_file: ""            # empty = the package's config/grasp_mapping.yaml
    use_experience: true        # approach from the grasp-experience database when it has one
    experience_db_path: ""      # empty = pbd_grasp.planning.experience.default_db_path()
    robust_retrieval: false     # rank learned grasps by quality x robustness instead of quality
    object_variant: "detailed"  # model the hand simulator uses: primitive | detailed
    plan_at: "to_pose"          # grasp the object where the demonstration left it (or from_pose)
