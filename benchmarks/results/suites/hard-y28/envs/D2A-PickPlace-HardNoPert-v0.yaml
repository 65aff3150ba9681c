# D2A-PickPlace-Hard-v0: every factor at once (supports and decoys, look-alikes, a wall), a moved camera, held-out shapes and colours.
# Every key is validated when d2a_bench registers the env (d2a_bench/config.py); the factors: docs/suites.md.
id: D2A-PickPlace-HardNoPert-v0
description: >-
  Pick a hexagonal prism or a carton (shapes and colours no training env holds) among
  copies of it and place it on a support's top behind a wall, with a decoy on the
  target's camera ray and the camera moved a little each episode; 128x128 RGB-D.

episode:
  frames: 49          # N video frames; N-1 actions (docs/design.md)
  fps: 8              # one action per frame period (0.125 s)

camera:
  pos_m: [1.25, -0.60, 0.95]     # world frame, z up, origin at the robot base
  lookat_m: [0.40, 0.0, 0.10]
  fovy_deg: 48
  width: 128
  height: 128
  # Per episode, uniform on each axis. Narrowed from {0.03, 0.02}: judges trained on the mix alone
  # replayed ground truth of the hard level at 25/40 with it, 36/40 at {0.01, 0.007}, 35/40 at none
  # (docs/suites.md, 'The hard level's camera and shapes').
  perturbation: {position_m: 0.0, lookat_m: 0.0}

render:
  # collision: the Panda's low-poly convex meshes (4.4 ms per RGB-D frame here);
  # visual: its detailed meshes (22 ms). At 128x128 they look almost the same.
  arm_geometry: collision
  show_target: false    # true draws the target region (debugging only)

depth:
  # Relative depth d = (z - near) / (far - near), clipped to [0, 1]; 0 = nearest.
  near_m: 0.85
  far_m: 2.0

physics:
  max_timestep_s: 0.004

scene:
  table: {half_size_m: [0.55, 0.55], centre_m: [0.45, 0.0]}
  object_region: {x_m: [0.34, 0.66], y_m: [-0.28, 0.28]}
  target_region: {x_m: [0.34, 0.66], y_m: [-0.28, 0.28]}
  min_start_target_distance_m: 0.28
  yaw_range_deg: [-90, 90]
  density_kg_m3: 400
  shapes:               # held out: no training env holds them (see held_out); a carton, not a bottle:
                        # round bodies slip out of the fingers under the judges' errors (docs/suites.md)
    hexprism: {apothem_m: [0.018, 0.024], half_height_m: [0.022, 0.030]}
    carton:   {half_width_m: [0.018, 0.022], half_height_m: [0.034, 0.042]}
  colours:              # held out too
    pink: [0.95, 0.45, 0.70]
    brown: [0.50, 0.30, 0.15]
    lime: [0.60, 0.90, 0.15]
  colour_jitter: 0.04
  distractors: {min: 2, max: 4, clearance_m: 0.03, lookalike: true, near_gap_m: [0.03, 0.07]}
  supports:             # boxes of several heights; the target is the top of one (or a spot of the table)
    levels_m: {table: [0.0, 0.0], low: [0.05, 0.08], high: [0.15, 0.20]}
    target_levels: {table: 1, low: 1, high: 1}    # weights
    start_levels: {table: 2, low: 1}
    half_size_m: [0.045, 0.050]   # square tops, turned to face the camera
    colour: [0.62, 0.56, 0.48]
    # A decoy: another level's surface on the target's camera ray, so that the object
    # resting on either projects to the same pixel; a fair coin picks which is the target.
    decoy_probability: 0.6
    decoy_pairs: [[low, high]]    # [table, high] stands too far apart along the ray to fit behind one wall
    decoy_jitter_px: 2.0          # the decoy's image moved off the target's by up to this [px]
    decoy_max_offset_px: 10.0     # and never more than this
    min_height_difference_m: 0.05
    # Toward / away: start and target on one camera ray, offset sideways to stay in view.
    toward_away_probability: 0.0   # a path along the camera ray cannot cross a wall facing it
    toward_away_offset_px: [6.0, 12.0]
    extra: {min: 0, max: 1}       # supports standing elsewhere
    clearance_m: 0.02
    hand_clearance_m: 0.08        # a box keeps this from the object where the hand grasps or places it

  obstacle:             # a wall across the path, between the camera and the target
    height_m: [0.18, 0.22]      # taller than the expert's 15 cm lift
    thickness_m: [0.02, 0.03]
    length_m: [0.30, 0.40]
    clearance_m: 0.11           # the target's centre to the wall's back face: the open hand's half width
    start_clearance_m: 0.14     # the start's to its front face: the forearm reaches over the wall there
    colour: [0.55, 0.58, 0.62]

success:
  # At the last frame: the object's centre within position_tolerance_m of the target
  # centre in the table plane, its bottom within rest_height_tolerance_m of the target
  # surface's top (a box's, or the table's), slower than rest_speed_m_s, not touching the fingers, and lifted at least
  # min_lift_m above its start at some point (pick-and-place, not a push);
  # every other object within max_other_displacement_m of its start;
  # and neither the arm nor the object ever touched the wall ('collided').
  position_tolerance_m: 0.04
  min_lift_m: 0.03
  rest_height_tolerance_m: 0.01
  rest_speed_m_s: 0.05
  max_other_displacement_m: 0.02

held_out:             # refused at registration if the training env holds any of them
  shapes: [hexprism, carton]
  colours: [pink, brown, lime]
  training_env: D2A-PickPlace-Mix-v0
