# MuJoCo cell simulator (node `hand_sim`, pbd_grasp.sim.HandSimulator; models/README.md).
/**/hand_sim:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    realtime: false          # true: pace the 1 kHz steps to the wall clock (catching up after stalls)
    start_timeout_s: 10.0    # no effort command for tick 0 this long after execute_grasp -> failed [s]
    tick_timeout_s: 0.05     # no command for the current tick this long -> hold the last one, count it [s]
    rt_priority: 0           # SCHED_FIFO priority of the node's threads (middleware one above); 0 = off
    lock_memory: true        # with rt_priority: mlockall (no page faults in the loop)
    spin_s: 0.0005           # busy-poll this long for the command before blocking [s] (0: block)
    resend_s: 0.02           # re-send the current state this often while its command is missing [s]
                             # (< tick_timeout_s: a lost state or command is re-sent before it times out)
    controller_lost_s: 1.0   # no effort command at all this long during an episode -> controller_lost [s]
    camera_rate_hz: 1.0      # /camera/image_raw while no episode runs (rendering ~10-30 ms); 0 = off
    markers_rate_hz: 30.0    # /scene/markers during an episode, per second of simulated time (and on every
                             # scene or controller phase change); 0 = no markers
    camera_width: 640
    camera_height: 480
    snapshot_dir: ""         # if set: a PNG of every final grasp (paper Fig. 6), <plan_id>.png
    variant: primitive       # primitive | detailed object models (paper Fig. 4)
    # Initial scene: names and x, y [m], phi [rad] per object in the table frame (table centre, z up).
    object_names: [rice_box, zip_disc_box, mug, bottle, orange]
    object_poses: [-0.25, 0.12, 0.3,   0.05, 0.22, -0.4,   0.28, 0.15, 1.2,   -0.28, -0.15, 0.0,
                   0.30, -0.12, 0.0]
    arm_base_m: [0.0, 0.55, 0.75]  # virtual arm shoulder (robot side of the table) [m]
    reach_m: 1.0                   # the arm reaches this far from its shoulder; a start beyond -> discarded_reach [m]
    wrist_offset_m: 0.0            # reach measured this far behind the palm (0.076: the BH8-280 wrist flange) [m]
    breakaway: false               # TorqueSwitch; false: distal fixed at 1/3 of the proximal (paper's model, default)
    breakaway_force_n: 3.0         # proximal-link contact force that releases the distal link [N]
