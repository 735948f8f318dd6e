# Training and recognition parameters of the RFCH object recognizer (pbd_grasp.vision;
# docs/facts.md, receptive-field co-occurrence histograms). `pbd-grasp train-vision` reads them
# and stores them in the model file, which node `object_recognizer` loads. Not a node: plain YAML in
# the parameter-file layout. Pixel sizes are in the top view of the table resampled from the camera image.
rfch_training:
  ros__parameters:
    # Top view of the table plane: extent in the table frame [m] and resolution [mm/px].
    view_x_m: [-0.5, 0.5]
    view_y_m: [-0.35, 0.85]  # beyond the far edge: tall objects' tops appear there
    view_mm_per_px: 3.5
    n_clusters: 48              # k-means cluster centres N (label vocabulary)
    colour_sigma_px: 1.0        # smoothing of the normalized colour r, g
    gradient_sigmas_px: [1.0]   # scales of |grad log I|
    laplacian_sigmas_px: [2.0]  # scales of the Laplacian of log I
    texture_weight: 0.5         # weight of texture vs colour dimensions in k-means distances
    lut_levels_colour: 32       # lookup-table cells per colour dimension (labels by table lookup)
    lut_levels_texture: 10      # lookup-table cells per texture dimension
    pair_distance_px: 5.0       # maximum distance of a counted label pair (17.5 mm at 3.5 mm/px)
    pair_directions: 4          # pair directions over the half circle (2 radii each)
    cell_px: 8                  # sliding-window stride and histogram cell [px]
    window_scale: 1.0           # search window side / object footprint side (footprint from training)
    # Histogram intersection a detection needs. It falls with the visible share (~0.85 x visible);
    # absent objects scored < 0.15 on 80 random scenes, a 43 %-visible mug 0.32, 50 % visible ~0.42.
    min_score: 0.25
    # Training views: grid of positions over the workspace (x, y counts) x rotations per position.
    training_grid: [3, 3]
    training_rotations: 4
    # Foreground = differs from the empty table: |log intensity change| (after the median change,
    # i.e. a global light change) or |change of r or g| above these.
    foreground_log_intensity: 0.12
    foreground_chroma: 0.02
    min_support: 0.6            # share of the fitted silhouette on the foreground (not the table)
    # Top face (rotation): resampled on its own plane at this resolution [mm/px], disc of this
    # fraction of the face's circumradius, compared at every angle step [deg].
    top_face_mm_per_px: 1.5
    top_face_radius_fraction: 0.9
    top_face_angle_step_deg: 1.0
    # Rotation after which an object looks the same [deg] (shape and texture): the rice box 180, the
    # square zip disc box 90; bottle and orange are not listed: symmetric, phi undefined.
    phi_period_deg: {rice_box: 180.0, zip_disc_box: 90.0, mug: 360.0}
    # Where training calibration, the benchmark and the tests put objects (table frame) [m].
    workspace_x_m: [-0.3, 0.3]
    workspace_y_m: [-0.2, 0.25]
