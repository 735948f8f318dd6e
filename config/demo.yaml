# The end-to-end demonstration `pbd-grasp demo` (pbd_grasp.graph.demo). Not a node: plain YAML.
# Poses in the table frame (origin table centre, x right, y away from the camera, z up): x, y [m], phi [rad].
scene:
  variant: primitive            # model the robot side simulates: primitive | detailed (paper Fig. 4)
  objects:                      # where the five objects rest before the demonstration
    rice_box:     {x: -0.25, y: 0.12, phi: 0.3}
    zip_disc_box: {x: 0.05,  y: 0.22, phi: -0.4}
    mug:          {x: 0.28,  y: 0.15, phi: 1.2}
    bottle:       {x: -0.28, y: -0.15, phi: 0.0}
    orange:       {x: 0.30,  y: -0.12, phi: 0.0}
# Where the teacher puts the moved object (x, y [m], phi [rad]); same for every object unless listed.
move_to:
  default: {x: 0.0, y: -0.05, phi: 0.5}
defaults:
  object: rice_box
  grasp: large_diameter         # one of the ten human grasp types (config/grasp_mapping.yaml)
  demonstrator: 7               # a held-out demonstrator of the recognizer (see docs/glove.md)
  seed: 1
# Time limits [s of wall time] for each step; a step that overruns names the node it waited for.
timeouts_s:
  graph_up: 60.0
  recognition: 15.0
  demonstration_margin: 20.0    # added to the demonstration's own duration
  plan: 15.0
  grasp: 120.0
