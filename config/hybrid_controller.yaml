# Hybrid force/position grasp controller (node `hybrid_controller`, pbd_grasp.control; paper sect. 3).
# q = (spread, f1, f2, f3 proximal) [rad]; x = T q; e per eq. (2); f = D e; torques F = T^T f.
/**/hybrid_controller:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    # The control law by name (entry points of group pbd_grasp.control_laws; `pbd-grasp laws`). The
    # parameters below are the hybrid law's; another law's go in a section of its name (position: {kp_finger: 1.0}).
    law: hybrid
    # T of eq. (1), row-major: x = (spread, total closure, centering, stability).
    transform: [1.0, 0.0, 0.0, 0.0,
                0.0, 0.5, 0.5, 1.0,
                0.0, 0.5, 0.5, -1.0,
                0.0, 1.0, -1.0, 0.0]
    # Diagonal of D: spread [N m/rad], closure force [N m/N], centering [N m/rad], stability [N m/rad].
    # A GraspPlan with non-zero gains overrides these for its episode. The force loop is pure P
    # (paper: f = D e), so its steady-state error is (pad lever ~0.13 m x pad force) / D[1]: 1.5 gives
    # ~5 % on a rice-box wrap; 2 and above chatter on the stiff pad contacts (tuned on rice_box).
    gains: [2.0, 1.5, 0.5, 0.5]
    close_force_n: 0.3          # closure-force set-point before contact: closing torque D[1] * this
    contact_threshold_n: 0.1    # filtered closure force that counts as first contact [N]
    ramp_s: 1.0                 # ramp from the contact force to the set-point [s] (Fig. 7)
    # First-order low-pass on the tactile pads (paper: "a low-pass filter", no cut-off given). The pad
    # force answers the torque within one 1 ms step (stiff contact), so the force loop is a discrete
    # first-order loop with pole 1 - a (1 + K), a = dt / (dt + 1 / (2 pi fc)), K = loop gain
    # ~ D[1] x 1.5 / (pad lever ~0.1 m) ~ 20: stable only for a (1 + K) < 2. 20 Hz (a = 0.11) made
    # fingertip grasps chatter (pad force 0 <-> 8 N every 3 ms); 10 Hz (a = 0.06) is stable with margin.
    filter_cutoff_hz: 10.0
    dt_s: 0.001                 # nominal tick [s] (1 kHz lockstep)
    torque_limit_nm: [1.0, 1.5, 1.5, 1.5]  # the motors' ctrlrange in models/barrett_hand/bh280.xml
    settle_tolerance: 0.1       # on target: |force - set-point| <= 10 % of the set-point
    settle_hold_s: 0.5          # on target this long in the hold phase -> settled [s]
    close_timeout_s: 3.0        # no contact this long after the start -> failed [s]
    lost_contact_s: 0.3         # force below the contact threshold this long after contact -> failed
    watchdog_s: 0.1             # no fresh state this long (wall clock) -> safe command [s]
    watchdog_action: hold       # hold: repeat the last command; open: open the fingers
    open_torque_nm: 0.2         # finger torque of the 'open' safe command [N m]
    default_force_setpoint_n: 5.0  # used when a plan's force_setpoint is 0 (paper: 5 N)
    status_rate_hz: 10.0        # /controller/status and /diagnostics
    rt_priority: 0           # SCHED_FIFO priority of the node's threads (middleware one above); 0 = off
    lock_memory: true        # with rt_priority: mlockall (no page faults in the loop)
    spin_s: 0.0005              # busy-poll this long for the next state before blocking [s] (0: block;
                                # pbd_grasp/lane/lockstep.py says why; `bench loop --spin-s` measures it)
    episode_log_dir: ""         # if set: a per-tick log of every episode, <plan_id>.npz (Fig. 7 plots)
    episode_log_max_s: 60.0     # longest episode log kept [s]
