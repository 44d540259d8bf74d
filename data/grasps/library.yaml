# Grasp library of the simulated Inspire-like hand (data/hand/inspire_right.xml).
#
# No public joint-angle table exists for the 14 grasp types of the FAH / BLaDA knowledge base
# (REFERENCE.md), so these postures are the project's own, designed for this hand and checked in
# MuJoCo (tests/hand/, docs/results/sim.md). Grasp-type meanings follow the tasks that use them
# in reference/mka_task_grasptype.json and reference/blada_kb_triples.txt.
#
# Every 6-vector is in actuator order [thumb_yaw, thumb_pitch, index, middle, ring, little],
# radians (ranges: thumb_yaw 0..1.30, thumb_pitch 0..0.52, fingers 0..1.34).
#   preshape:    posture during pre-grasp and approach
#   targets:     coarse-grasp targets J
#   tighten:     fingers that flex further by tighten_delta_rad after the coarse grasp
#                (empty for tool-use grasps: REFERENCE.md found extra tightening rotates the
#                tool onto the functional finger)
#   press:       the functional finger's motion: actuator and the target it is driven to under
#                its force limit (it stalls where the part bottoms out); twist for open
#   part_targets: optional J for one functional part (g_a) calibrated with its own placement
#   wrist:       how the hand base is mounted when this grasp executes (sim.wrist: library):
#                rigid (a mocap body, the default) or impedance (an arm's Cartesian
#                impedance, stages.hand.model.WristImpedance); part_wrist: the same per
#                functional part. Chosen on the library cases (docs/results/sim.md, session 30):
#                a placement keeps the mount it works with.
#   thumb_yaw is a discrete choice (opposed 1.3 or lateral 0.3) and is stored with the template.
# Force profiles (fingertip N per actuator; 10 N is the real hand's limit) are applied as
# actuator torque limits, torque = force x 0.1 m (stages/hand/model.py).

force_profiles:
  strong: {functional: 10.0, other: 10.0}
  medium: {functional: 7.5, other: 10.0}
  weak: {functional: 5.0, other: 8.0}
  none: {functional: 10.0, other: 10.0}

tighten_delta_rad: 0.15

grasp_types:
  grasptype_1:
    description: power grasp of a pistol handle, index finger on the trigger (press drill, spray bottle)
    tool_use: true
    functional_finger: index_finger
    preshape: [1.30, 0.00, 0.00, 0.00, 0.00, 0.00]
    # thumb pitch at its limit, ring and little eased: calibrated with the placement on the
    # library drill (stages/hand/calibrate.py)
    targets: [1.30, 0.52, 0.66, 1.28, 1.07, 1.17]
    # the spray bottle's narrow neck: calibrated with its own placement (calibrate.py)
    # (session 30: searched with the compliant wrist)
    part_targets: {spray_bottle_button: [1.30, 0.42, 1.1891, 0.9896, 1.34, 1.34]}
    # drill press 0.75 -> 1.00 with the compliant wrist; the sprayer's placement searched
    # with it: 0.40 (rigid) -> 1.00
    wrist: impedance
    tighten: []
    press: {actuator: index, target_rad: 1.34}
  grasptype_2:
    description: cylindrical power grasp of a rod or handle, thumb wrapped (hold hammer, screwdriver, spatula)
    tool_use: false
    functional_finger: none
    preshape: [1.30, 0.00, 0.00, 0.00, 0.00, 0.00]
    targets: [1.30, 0.40, 1.20, 1.20, 1.20, 1.20]
    tighten: [thumb_pitch, index, middle, ring, little]
    press: null
  grasptype_3:
    description: power grasp of a cylinder with the thumb pressing a side switch (click flashlight)
    tool_use: true
    functional_finger: thumb
    preshape: [0.30, 0.00, 0.00, 0.00, 0.00, 0.00]
    targets: [0.30, 0.10, 1.20, 1.20, 1.20, 1.20]
    tighten: []
    press: {actuator: thumb_pitch, target_rad: 0.52}
  grasptype_4:
    description: overhand press with the fingers flat on a lever (press or click stapler)
    tool_use: true
    functional_finger: middle_finger
    preshape: [0.30, 0.00, 0.20, 0.20, 0.20, 0.20]
    targets: [0.30, 0.10, 0.40, 0.40, 0.40, 0.40]
    tighten: []
    press: {actuator: middle, target_rad: 1.00}
  grasptype_5:
    description: lateral pinch between thumb and the side of the index (clamp plug)
    tool_use: false
    functional_finger: none
    preshape: [0.30, 0.00, 0.60, 1.00, 1.00, 1.00]
    targets: [0.30, 0.45, 0.80, 1.30, 1.30, 1.30]
    tighten: [thumb_pitch]
    press: null
  grasptype_6:
    description: precision pinch of a thin blade between thumb, index and middle (clamp knife)
    tool_use: false
    functional_finger: none
    preshape: [1.30, 0.00, 0.20, 0.20, 0.00, 0.00]
    targets: [1.30, 0.40, 0.75, 0.75, 0.30, 0.30]
    tighten: [thumb_pitch, index, middle]
    press: null
  grasptype_7:
    description: large-diameter wrap of a bottle, cup or drill body (hold bottle, cup, drill)
    tool_use: false
    functional_finger: none
    preshape: [1.30, 0.00, 0.00, 0.00, 0.00, 0.00]
    # calibrated with the placement on the library bottle (stages/hand/calibrate.py;
    # session 30: searched with the compliant wrist)
    targets: [1.1470, 0.1759, 1.1226, 1.0752, 1.3400, 1.3400]
    # the drill's raked grip: calibrated with its own placement (calibrate.py; session 30:
    # searched with the compliant wrist on trials with erred keypoints)
    part_targets: {drill_handle: [0.9394, 0.5076, 1.2454, 1.2951, 0.8233, 1.34],
                   spray_bottle_body: [0.9555, 0.3596, 1.1835, 1.1651, 0.9462, 1.34]}
    # the compliant wrist lets the hand centre itself on a standing part: bottle 0.40 -> 0.70,
    # drill 0.60 -> 0.90, spray bottle 0.65 -> 0.85
    wrist: impedance
    tighten: [thumb_pitch, index, middle, ring, little]
    press: null
  grasptype_8:
    description: spherical grasp of a knob or round head, fingers spread (hold doorknob, kettle, flashlight)
    tool_use: false
    functional_finger: none
    preshape: [1.30, 0.00, 0.00, 0.00, 0.00, 0.00]
    targets: [1.30, 0.35, 0.85, 0.85, 0.85, 0.85]
    tighten: [thumb_pitch, index, middle, ring, little]
    press: null
  grasptype_9:
    description: hook grasp over a bar, thumb alongside (hold door handle)
    tool_use: false
    functional_finger: none
    preshape: [0.30, 0.00, 0.00, 0.00, 0.00, 0.00]
    targets: [0.30, 0.00, 1.30, 1.30, 1.30, 1.30]
    tighten: [index, middle, ring, little]
    press: null
  grasptype_10:
    description: palm over the object, index fingertip on a button or key (click mouse, kettle switch, light switch)
    tool_use: true
    functional_finger: index_finger
    # the thumb comes in tucked as it will stay: swung open (yaw 1.30, pitch 0) it reached
    # the table beside the mouse before the hand did and went 10-32 mm into it (session 29)
    preshape: [0.11, 0.19, 0.10, 0.30, 0.30, 0.30]
    targets: [1.30, 0.30, 0.30, 0.70, 0.70, 0.70]
    # the mouse, clicked palm-down where it lies: calibrated with its own placement (calibrate.py)
    part_targets: {mouse_button: [0.1125, 0.1888, 0.2656, 0.8216, 0.1629, 0.7037]}
    tighten: []
    press: {actuator: index, target_rad: 1.00}
  grasptype_11:
    description: handle grasp with the index extended along the spine (hold knife, scissors closed)
    tool_use: false
    functional_finger: none
    preshape: [1.30, 0.00, 0.00, 0.00, 0.00, 0.00]
    targets: [1.30, 0.40, 0.30, 1.20, 1.20, 1.20]
    tighten: [thumb_pitch, middle, ring, little]
    press: null
  grasptype_12:
    description: pinch of a cap or wheel rim from above, twisted by the wrist (open bottle, valve)
    tool_use: true
    functional_finger: middle_finger
    preshape: [1.30, 0.00, 0.20, 0.20, 0.20, 0.20]
    # Found by a search on the bolted library valve (docs/results/sim.md; session 30: with
    # the compliant wrist): the fingers hook the rim with the thumb nearly straight and
    # follow the wrist's 60 deg twist.
    targets: [1.30, 0.1819, 1.2711, 1.0201, 1.2452, 1.34]
    wrist: impedance  # valve 0.75 -> 0.95
    tighten: []
    press: {actuator: wrist_twist, target_rad: 1.05}
  grasptype_13:
    description: scissor grip, thumb and middle finger in the loops (grip scissors)
    tool_use: true
    functional_finger: thumb
    preshape: [1.30, 0.00, 0.30, 0.30, 0.30, 0.30]
    targets: [1.30, 0.25, 0.60, 0.90, 0.90, 0.90]
    tighten: []
    press: {actuator: thumb_pitch, target_rad: 0.52}
  grasptype_14:
    description: two-handle squeeze between palm-side fingers and thumb (grip pliers)
    tool_use: true
    functional_finger: middle_finger
    preshape: [1.30, 0.00, 0.30, 0.30, 0.30, 0.30]
    targets: [1.30, 0.30, 0.90, 0.90, 0.90, 0.90]
    tighten: []
    press: {actuator: middle, target_rad: 1.34}

# A hold of a rod or handle lying on the table (approached within max_approach_deg of straight
# down) is a table scoop instead of the grasp type's posture (stages/hand/scoop.py): palm down,
# the hand's y along the part's axis, turned by tilt_deg about it (positive: fingertips down),
# the part's top point p1 at p1_in_hand (m, hand base frame; with table_depth_m its x is the
# table's depth below the hand base plus p1's height above the table, so that the fingers meet
# the table alike for thick and thin parts), fingers half curled beyond the part and the
# opposed thumb hanging on its near side (preshape); while the fingers close to
# targets, the hand slides by sweep_m (m, hand base frame: -z is along the fingers), so that
# the thumb runs along the table under the part's near side and rolls it into the fingers.
# force_n: fingertip force limits (N). Calibrated with stages.hand.lying_grid on the library
# cases of stages.hand.fsr_cases (docs/results/sim.md, session 21): one posture for the
# flashlight, hammer and umbrella; parts: optional postures per functional part (g_a).
# wrist: the scoops' mount (rigid: the table pushes a compliant hand off the path that puts
# the thumb under the part; flashlight 0.75 -> 0.10).
lying_scoop:
  max_approach_deg: 30.0
  wrist: rigid
  default:
    tilt_deg: 5.0
    table_depth_m: -0.066
    p1_in_hand: [-0.036, 0.005, -0.125]   # x replaced by table_depth_m + p1's height
    preshape: [1.30, 0.30, 0.50, 0.50, 0.50, 0.50]
    targets: [1.30, 0.52, 1.20, 1.20, 1.20, 1.20]
    force_n: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
    sweep_m: [0.0, 0.0, -0.06]
  parts:
    pliers_handle:   # flatter (14 mm tall): the table closer, fingers to their limit, a shorter sweep
      tilt_deg: 6.5
      table_depth_m: -0.061
      p1_in_hand: [-0.036, 0.0, -0.13]
      preshape: [1.30, 0.30, 0.50, 0.50, 0.50, 0.50]
      targets: [1.30, 0.52, 1.34, 1.34, 1.34, 1.34]
      force_n: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
      sweep_m: [0.0, 0.0, -0.05]
    umbrella_handle:   # 1 cm toward the handle's end, a 3 cm sweep, the thumb lower: 0.75 against 0.37 (six orthogonal directions)
      tilt_deg: 3.3
      table_depth_m: -0.065
      p1_in_hand: [-0.036, 0.015, -0.12]
      preshape: [1.30, 0.22, 0.59, 0.59, 0.59, 0.59]
      targets: [1.30, 0.49, 1.22, 1.22, 1.22, 1.22]
      force_n: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
      sweep_m: [0.0, 0.0, -0.032]
    hammer_handle:   # less tilt, 2 cm toward the handle's end, the thumb lower: 0.78 against 0.58 (seeds 0 / 5 / 3, six orthogonal directions)
      tilt_deg: 1.9
      table_depth_m: -0.065
      p1_in_hand: [-0.034, 0.021, -0.118]
      preshape: [1.30, 0.22, 0.40, 0.40, 0.40, 0.40]
      targets: [1.30, 0.46, 1.29, 1.29, 1.29, 1.29]
      force_n: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]
      sweep_m: [0.0, 0.0, -0.064]
