# tasc user profile, fitted by `tasc calibrate-user` (docs/replay.md "Calibration") on unassisted (teleop) trials only
# targets: datasets/calibration/paper-sim-teleop.csv; start: configs/users/human.yaml; seed 0, 10 users per task
# fitted: key_translation_step_m hold_mean_s think_pause_mean_s think_pause_probability
model: keyboard
description: "keyboard user fitted to the paper's Teleop row (Table I)"
key_translation_step_m: 0.015800000000000005
key_rotation_step_rad: 0.075
wrong_key_probability: 0.02
tap_distance_m: 0.02
joystick_linear_mps: 0.1
joystick_angular_radps: 0.4
joystick_slow_distance_m: 0.03
joystick_slow_angle_rad: 0.2
reaction_time_s: 0.25
position_tolerance_m: 0.005
waypoint_tolerance_m: 0.015
rotation_tolerance_rad: 0.12
grasp_rotation_tolerance_rad: 0.2
orientation_distance_m: 0.1
carry_orientation_distance_m: 0.25
position_noise_m: 0.002
rotation_noise_rad: 0.02
pregrasp_distance_m: 0.07
approach_height_m: 0.08
place_clearance_m: 0.01
insert_depth_m: 0.03
comfortable_reach_m: 0.55
reach_weight_per_m: 20
wrist_weight_rad: 3
fight_margin_rad: 0.01
fight_pause_s: 1
hold_mean_s: 0.1
hold_sigma: 0.5
think_pause_mean_s: 1.5919139282226562
think_pause_sigma: 0.5
think_pause_probability: 0.29055419947574007
counter_rotation_s: 0.8
stuck_time_s: 0.6
backoff_distance_m: 0.08
open_angle_rad: 1
pull_step_rad: 0.2
backoff_attempts: 3
