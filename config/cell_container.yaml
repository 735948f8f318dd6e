# One process hosting several of the cell's nodes on one executor (node `cell_container`,
# pbd_grasp.nodes.cell_container). The hosted nodes read their own sections (hand_sim:, ...) of the
# --params-file(s) given to the process.
/**/cell_container:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    nodes: ["hand_sim", "hybrid_controller"]  # any of hand_sim, hybrid_controller, glove, grasp_classifier, object_recognizer, grasp_mapper
