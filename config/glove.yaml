# Simulated data glove + wrist tracker (node `glove`, pbd_grasp.glove). Sources: docs/glove.md.
/**/glove:  # any namespace (--ros-args -r __ns:=/cell2)
  ros__parameters:
    rate_hz: 100.0            # CyberGlove and magnetic trackers stream at ~100 Hz
    frame_id: "table"         # tracker poses are in the table frame (origin table centre, z up)
    demonstrator: 0           # who wears the glove when a StartDemonstration request leaves it at 0
    idle_publish: true        # stream the resting hand between demonstrations (segmenter baseline)
    settle_s: 1.0             # a new demonstrator rests this long before their demonstration starts [s]
    variability:
      scale: 1.0                # multiplies every spread below (benchmark sweeps 0.5 .. 3)
      hand_scale_std: 0.06      # hand length ~ 19 cm, SD ~ 1.1 cm across adults (~6 %)
      gain_std: 0.08            # per-sensor gain error of a per-user calibration (log-normal SD)
      offset_std_deg: 5.0       # per-sensor offset; calibrated CyberGlove RMSE ~5-10 deg (Heinrich 2024)
      noise_std_deg: 0.5        # white noise; CyberGlove resolution < 1 deg
      rest_std_deg: 3.0         # personal relaxed-hand posture
      style_std_deg: 5.0        # personal way of forming each grasp type, per sensor
      trial_std_deg: 3.0        # re-grasp repeatability; glove repeatability 5.5-5.7 deg reported
      speed_log_std: 0.20       # personal speed factor, log-normal (0.8x .. 1.2x at 1 SD)
      phase_log_std: 0.15       # duration jitter of each phase of one demonstration
      tilt_std_deg: 12.0        # wrist tilt at the grasp (personal, and again per trial)
      tracker_pos_std_m: 0.0018 # magnetic tracker static accuracy ~1.8 mm RMS
      tracker_rot_std_deg: 0.5  # and ~0.5 deg RMS
