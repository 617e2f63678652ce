# The default pickcell cell, modelled on the experimental cell of the paper (section 7):
# a UR10 on a worktable, a Robotiq 2F-85 gripper with a camera beside it on the flange, a
# backlit vibratory light table well within reach, and a press whose fixture sits in a
# narrow throat behind an obstacle wall, whose top is 175 mm above the light table (between
# the paper's IP1 at 130 mm and IP2 at 220 mm).
#
# Frames: everything is in the robot's URDF `base_link` (REP-103: x forward, z up) unless a
# key says otherwise. Lengths in the unit the key names; angles of poses in degrees as URDF
# roll-pitch-yaw. Paths are relative to this file.
format_version: 1
name: "pickcell default cell (UR10, 2F-85, ring terminal, press behind a wall)"

robot:
  urdf: ../data/robots/ur10/ur10.urdf
  ik_model: ur10
  base_link: base_link
  tool_link: tool0
  vmax_rad_s: 0.2667      # the paper's limits, every joint
  amax_rad_s2: 0.6667
  joints: {}              # position limits from the URDF (+-2 pi, elbow +-pi)
  allowed_collisions:
    - [base_link_inertia, worktable]   # the base stands on the worktable

gripper:
  urdf: ../data/robots/robotiq_2f85/robotiq_2f85.urdf
  finger_joint: finger_joint
  pad_links: [left_inner_finger_pad, right_inner_finger_pad]
  pad_thickness_mm: 6.35
  mount: { xyz_m: [0.0, 0.0, 0.0], rpy_deg: [0.0, 0.0, 0.0] }
  # TCP 2 mm inside the pad tips (pad tips at z = 0.163 m when closed on a 5.6 mm barrel)
  tcp: { xyz_m: [0.0, 0.0, 0.161], rpy_deg: [0.0, 0.0, 0.0] }
  travel_opening_mm: 40.0

camera:
  # IDS-like 5 MP mono camera (3.45 um pixels) with an 8 mm lens
  width_px: 2448
  height_px: 2048
  k_px: [2320.0, 0.0, 1224.0, 0.0, 2320.0, 1024.0, 0.0, 0.0, 1.0]
  distortion_model: plumb_bob
  d: [-0.08, 0.05, 0.0004, -0.0003, 0.0]
  # beside the gripper body, optical axis parallel to the approach axis
  mount: { xyz_m: [0.085, 0.0, 0.03], rpy_deg: [0.0, 0.0, 0.0] }
  body_size_mm: [40.0, 40.0, 70.0]
  body_centre: { xyz_m: [0.0, 0.0, -0.025], rpy_deg: [0.0, 0.0, 0.0] }

light_table:
  pose: { xyz_m: [0.70, 0.15, 0.08], rpy_deg: [0.0, 0.0, 0.0] }
  inner_size_mm: [400.0, 300.0]
  wall_height_mm: 40.0
  wall_thickness_mm: 10.0
  body_height_mm: 80.0
  markers_mm: [[-180.0, -130.0], [180.0, -130.0], [180.0, 130.0], [-180.0, 130.0]]
  marker_diameter_mm: 10.0

press:
  # a C-frame press whose throat opens towards the robot
  pose: { xyz_m: [0.25, -0.70, 0.0], rpy_deg: [0.0, 0.0, 110.0] }
  body:
    - { name: press_base,   pose: { xyz_m: [0.0, 0.0, 0.04] },   size_mm: [240.0, 200.0, 80.0] }
    - { name: press_column, pose: { xyz_m: [-0.09, 0.0, 0.24] }, size_mm: [60.0, 200.0, 320.0] }
    - { name: press_head,   pose: { xyz_m: [-0.01, 0.0, 0.37] }, size_mm: [220.0, 200.0, 60.0] }
    - { name: press_ram,    pose: { xyz_m: [0.02, 0.0, 0.30] },  size_mm: [40.0, 40.0, 80.0] }
  # fixture frame: centre of the slot floor; the tongue stands in a 2 mm slot along y
  fixture_pose: { xyz_m: [0.02, 0.0, 0.12], rpy_deg: [0.0, 0.0, 0.0] }
  fixture:
    - { name: fixture_front_jaw, pose: { xyz_m: [0.011, 0.0, -0.016] }, size_mm: [20.0, 40.0, 48.0] }
    - { name: fixture_back_jaw,  pose: { xyz_m: [-0.011, 0.0, -0.016] }, size_mm: [20.0, 40.0, 48.0] }
    - { name: fixture_floor,     pose: { xyz_m: [0.0, 0.0, -0.02] },    size_mm: [2.0, 40.0, 40.0] }
  # the ring terminal stands in the slot: ring down, barrel up, tongue normal along +x
  placing_pose: { xyz_m: [-0.0006, 0.0, 0.005], rpy_deg: [0.0, -90.0, 180.0] }

obstacle_wall:
  name: obstacle_wall
  pose: { xyz_m: [0.65, -0.30, 0.1275] }
  size_mm: [700.0, 20.0, 255.0]

worktable:
  name: worktable
  pose: { xyz_m: [0.45, -0.10, -0.025] }
  size_mm: [1600.0, 1800.0, 50.0]

part:
  name: "ring terminal M5, 6 mm2 (copper)"
  mesh: ../data/parts/ring_terminal_m5_6mm2.stl
  mesh_scale_to_m: 0.001
  density_kg_m3: 8960.0

grasps:
  - name: barrel pinch from above
    rest_normal_part: [0.0, 0.0, -1.0]    # lying flat on the tongue
    # TCP on the barrel axis at its middle; approach down (-z of the part), fingers close along y
    t_part_tcp: { xyz_m: [0.016, 0.0, 0.0028], rpy_deg: [0.0, 180.0, 0.0] }
    pregrasp_opening_mm: 16.0
    grasp_opening_mm: 5.6
    pick_retreat_mm: [0.0, 0.0, 40.0]     # straight up from the table
    place_retreat_mm: [50.0, 0.0, 10.0]   # out of the press throat and a little up

# ICP: tool0 above the table, pointing down, so that the camera looks at the table centre
# from 0.55 m
image_capture_pose: { xyz_m: [0.615, 0.15, 0.66], rpy_deg: [180.0, 0.0, 0.0] }

safety_distance_mm: 4.0
contact_clearance_mm: 0.5   # fingers vs table at GP, vs fixture at PP

# Reference database of silhouettes (paper 5.2): every stable pose rendered from the ICP over
# a grid of positions and yaws. The steps come from `pickcell reference-db --study` (see
# README, "Reference database").
reference_db:
  position_step_mm: 40.0
  yaw_step_deg: 2.0
  wall_margin_mm: 20.0          # no entries nearer the walls (such parts are obstacles)
  feature_resolution_mm: 0.02   # pixel of the top view the holes and axes are measured in
  lookup_box_slack_px: 4.0      # added to the measured half-cell change of the box size
  lookup_centre_slack_px: 4.0   # added to the measured half-cell distance in the image

# PRM roadmap and precomputed paths (paper 5.6, 7)
planning:
  roadmap_nodes: 2000
  roadmap_neighbours: 5
  roadmap_seed: 1
  precomputed_grid: [4, 5, 8]        # places along x, along y, yaws
  precomputed_wall_margin_mm: 40.0   # the gripper does not fit nearer the walls
