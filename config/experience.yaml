# The grasp-experience database and the learning sweeps (pbd_grasp.planning.experience, pbd_grasp.learning.sweep).
# Read by `pbd-grasp learn/evaluate` and by grasp_mapper (which retrieves approaches from the database).
experience:
  ros__parameters:
    # SQLite file. Empty = the user data dir: $XDG_DATA_HOME/pbd_grasp/experience.sqlite
    # (~/.local/share/pbd_grasp/experience.sqlite). A relative path is relative to the current
    # directory. The environment variable PBD_GRASP_EXPERIENCE_DB overrides this value.
    db_path: ""
    # Where the object rests for learning sweeps, table frame [m, m, rad].
    object_pose: [0.0, 0.0, 0.0]
    # Spherical grid of the paper (section 4): 9 theta x 17 phi x 9 psi = 1,377 approaches.
    n_theta: 9
    n_phi: 17
    n_psi: 9
    # theta spans pole to pole [rad]: approaches from below the table are discarded by the simulator.
    theta_range_rad: [0.0, 3.141592653589793]
    # Start distance of the palm from the object's centre of mass [m]; the hand then moves to contact.
    standoff_m: 0.25
    # Preshapes, strategies, the retraction d and its count (six, paper section 4) and the dynamic
    # grasp duration come from config/grasp_mapping.yaml (barrett_schemes). Kinematic precision sweeps
    # try every k * d, k = 1..6 (x6 -> 8,262 attempts); a dynamic precision sweep runs one 5-s episode
    # per approach (1,377, paper section 5.1) retracted by this many steps d (decision: 1, so the
    # fingertips, not the palm, meet the object).
    dynamic_retraction_steps: 1
    # Seed of the sweeps (random displacements, pose errors); every job derives its own from it.
    seed: 0
