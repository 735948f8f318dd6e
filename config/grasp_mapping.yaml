# THE human-to-Barrett grasp mapping (paper Fig. 1; docs/facts.md section 1), read by pbd_grasp.planning.mapping.
# Ten human grasps of Cutkosky's taxonomy -> three BarrettHand grasps, each with its execution scheme:
# preshape, strategy, retraction steps, force set-point and controller settings. Change it here only.
#
# Units: angles [rad], lengths [m], forces [N], durations [s]. preshape_rad = initial (spread, f1, f2,
# f3 proximal); spread = rotation of F1 and F2 each (bh280.xml): 0 puts F1, F2 side by side opposite
# F3, pi/3 puts the three fingers 120 deg apart. gains = diagonal of D of the hybrid controller
# (spread [N m/rad], closure force [N m/N], centering [N m/rad], stability [N m/rad]); see
# config/hybrid_controller.yaml. Strategies (paper section 4): power = approach until contact, then
# close; precision = after contact retract `retraction_distance_m` up to `retractions` times, closing
# again on the fingertips after each.

# Execution schemes shared by the human grasps that map onto the same Barrett grasp (YAML anchors;
# a human grasp entry below may override any field).
barrett_schemes:
  wrap: &wrap
    barrett_grasp: wrap
    strategy: power
    # Fully open (BH8-280 home: fingers straight out in the palm plane, F1/F2 opposite F3): the
    # palm meets the object first, then the fingers sweep in from ~15 cm out and wrap it. Curled
    # preshapes (0.2 rad) made the fingertips touch first and close away from the palm.
    preshape_rad: [0.0, 0.0, 0.0, 0.0]
    retractions: 0
    retraction_distance_m: 0.0
    force_setpoint_n: 5.0                      # paper section 5.1: 5 N
    gains: [0.0, 0.0, 0.0, 0.0]                # all 0: the tuned D of config/hybrid_controller.yaml
    duration_s: 5.0                            # paper: a 5-s grasping sequence
  two_finger_thumb: &two_finger_thumb
    barrett_grasp: two_finger_thumb
    strategy: precision
    # Open like the wrap; the retraction (not a curl) makes it a fingertip grasp: the open fingertips
    # stand 45 mm in front of the palm (distal offset), so after retracting k * d the pads close on
    # the object's sides (paper Fig. 6). Curling the fingers (0.6 rad puts the tips ~10 cm in front of
    # the palm) makes them hit the table before the palm reaches a low object (orange, zip disc box).
    preshape_rad: [0.0, 0.0, 0.0, 0.0]
    retractions: 6                             # paper section 4: the hand is retracted six times
    retraction_distance_m: 0.01                # d per retraction (distal link ~50 mm, in steps)
    force_setpoint_n: 5.0
    gains: [0.0, 0.0, 0.0, 0.0]                # all 0: the tuned D of config/hybrid_controller.yaml
    duration_s: 5.0
  precision_disc: &precision_disc
    barrett_grasp: precision_disc
    strategy: precision
    preshape_rad: [1.0471975511965976, 0.0, 0.0, 0.0]  # spread pi/3: fingers 120 deg apart; open as above
    retractions: 6
    retraction_distance_m: 0.01
    force_setpoint_n: 5.0
    gains: [0.0, 0.0, 0.0, 0.0]                # all 0: the tuned D of config/hybrid_controller.yaml
    duration_s: 5.0

human_grasps:
  large_diameter:     {<<: *wrap, cutkosky_number: 1}
  small_diameter:     {<<: *wrap, cutkosky_number: 2}
  medium_wrap:        {<<: *wrap, cutkosky_number: 3}
  adducted_thumb:     {<<: *wrap, cutkosky_number: 4}
  thumb_4_finger:     {<<: *two_finger_thumb, cutkosky_number: 6}
  thumb_index_finger: {<<: *two_finger_thumb, cutkosky_number: 9}
  # The power sphere uses the disc preshape but is executed as a power grasp (docs/facts.md section 1).
  power_sphere:       {<<: *precision_disc, cutkosky_number: 11, strategy: power, retractions: 0,
                       retraction_distance_m: 0.0, preshape_rad: [1.0471975511965976, 0.0, 0.0, 0.0]}
  precision_disk:     {<<: *precision_disc, cutkosky_number: 12}
  precision_sphere:   {<<: *precision_disc, cutkosky_number: 13}
  tripod:             {<<: *precision_disc, cutkosky_number: 14}

# Approach used when the grasp-experience database has no learned grasp for (object, Barrett grasp):
# theta [rad] polar angle of the hand from the object's +z (0 = from above, pi/2 = from the side),
# phi [rad] azimuth about the object's +z, psi [rad] hand roll, standoff [m] palm start distance from
# the centre of mass. Chosen from the kinematic sweeps of the open-hand model (models/barrett_hand)
# and checked kinematically and dynamically (pbd_grasp.learning.execution.run_episode, precision grasps
# retracted retractions x d as the mapper executes them); FC = force closure, k/d = kinematic/dynamic.
# Wraps from the side across the short side (palm on the narrow face, F3 against F1/F2), the mug's
# from the side opposite its handle (+x); fingertip grasps from above.
default_approaches:
  rice_box:
    wrap:             {theta: 1.5707963267948966, phi: 0.0, psi: 0.0, standoff: 0.25}  # FC k, d
    two_finger_thumb: {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k, d
    precision_disc:   {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k, d
  zip_disc_box:
    # 45 mm high and 110 mm wide: the open hand cannot wrap it from the side (palm below the table
    # top) nor from above (wider than the 10 cm between the finger joints); this oblique approach
    # is one of the two FC wraps of the kinematic sweep (dynamically the box slides out: failed).
    wrap:             {theta: 1.178, phi: 2.218, psi: 0.0, standoff: 0.25}                # FC k only
    two_finger_thumb: {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k, d
    precision_disc:   {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k, d
  mug:
    # FC k, d:
    wrap:             {theta: 1.5707963267948966, phi: 3.141592653589793, psi: 0.0, standoff: 0.25}
    two_finger_thumb: {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k, d
    precision_disc:   {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k (primitive), d (detailed)
  bottle:
    wrap:             {theta: 1.5707963267948966, phi: 0.0, psi: 0.0, standoff: 0.25}  # FC k, d
    two_finger_thumb: {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k, d (primitive)
    precision_disc:   {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k (primitive)
  orange:
    # An 8 cm sphere on the table: wrapping fingers reach the table before they pass its equator (no
    # FC wrap in the sweeps); fingertip grasps from above work.
    wrap:             {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # no FC
    two_finger_thumb: {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k, d
    precision_disc:   {theta: 0.0, phi: 0.0, psi: 0.0, standoff: 0.25}                # FC k
