# Parameters of the singularity monitor node (`ros2 run pr_singularity_monitor monitor
# --ros-args --params-file share/pr_singularity_monitor/config/monitor.yaml`).
# The limits are the paper's calibrated ones (sec. 4.2); the `calibrate` tool writes a file of
# this layout with limits measured on your robot. Every parameter is read-only at run time.
# Keyed "/**": applies to this node under any namespace or node name (-r __ns:=/robot1);
# topic names are relative, so the namespace moves them too.
/**:
  ros__parameters:
    input_profile: ros              # ros (PoseStamped + JointState) | pr4dof (the builders' topics)
    pose_topic: mocap/platform/pose
    joint_states_topic: joint_states
    joint_names: [q13, q23, q33, q42]   # other joints in the same JointState are ignored
    pose_source: both               # both | mocap | encoders (see docs/fail-safety.md)
    core: compiled                  # compiled (C++ pr_singularity_core) | python (the reference)
    initial_pose: [0.0, 0.70, 0.0, 0.0]  # encoders: where the robot rests at start (m, m, rad, rad)
    max_actuator_speed_m_s: 0.5     # a faster joint step is a glitch (BAD_INPUT) (m/s)
    base_frame_id: base_link
    mocap_frame_id: ""              # required frame of incoming poses; "" accepts any
    mocap_to_base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]     # x y z (m) qx qy qz qw
    body_to_platform: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]  # x y z (m) qx qy qz qw
    geometry_file: ""               # "" = shipped Table 1 geometry
    det_jd_limit: 0.015             # stop below |det_jd| (m^2: belongs to one build, calibrate per build)
    omega_limit_deg: 1.80           # stop below min Omega_ij (deg)
    omega_limits_deg: []            # per pair 12 13 14 23 24 34 (deg, doubles); 0.0 = not judged
    warn_margin: 0.2                # WARN below 1.2 x each limit; the speed_scale band
    speed_scale_leaving_multiplier: 1.0  # > 1: speed_scale rises slower when leaving (MoveIt: 2)
    velocity_window_s: 0.1          # time_to_limit_s: slope of r over this window (s)
    prediction_horizon_s: 0.5       # REASON_PREDICTED (WARN) while time_to_limit_s is below (s)
    assembly_mode: 0                # +1 / -1, or 0 = learn from the first valid pose
    y_offset_max_m: 0.01            # reject |y| of O_m above this (m)
    off_model_max_deg: 3.0          # reject rotations further than this from Ry*Rz (deg)
    ik_residual_max_m: 0.01         # stop when mocap and encoders disagree by more (m)
    branch_tolerance_m: 0.02        # stop when O_m leaves the starting assembly branch by more (m)
    branch_tolerance_deg: 5.0       # ... or its angles by more (deg)
    pose_timeout_s: 0.05            # stop when no pose was accepted for this long (s)
    joint_state_timeout_s: 0.05     # stop when no joint state was accepted for this long (s)
    max_sample_age_s: 0.1           # reject samples older than this (node clock - stamp, s);
                                    # 0 disables it (unsynchronised hosts; use chrony / NTP)
    max_future_s: 0.1               # reject stamps later than now + this (s)
    max_stamp_skew_s: 0.05          # pose vs its joint state, and vs the newest joint state (s)
    reset_window_s: 0.2             # a reset needs this long (and 3 samples) of clean input (s)
    state_file: ""                  # "" = $ROS_HOME/pr_singularity_monitor/<node name>.json
    watchdog_period_s: 0.01         # steady-clock watchdog period (s)
    stop_publish_rate_hz: 20.0      # /singularity/stop republish rate (Hz)
    diagnostics_period_s: 1.0       # /diagnostics period (s)
    calibration_source: ""          # provenance of the limits; the calibrate tool fills it
    sensor_qos_depth: 1             # 1: judge the newest sample (live); deep + reliable: every one
    sensor_qos_reliable: false      # true: reliable inputs (lossless replays in CI)
    # input_profile pr4dof (docs/rehab-stack.md): the builders' relative topic names
    robot_config_params: []         # pr4dof: their 11-vector (m, rad); set = wins over geometry_file
    pr4dof_pose_input: sync         # sync = PRArrayH x_mocap_sync | mocap = PRMocap x_coord_mocap | coord = PRArrayH x_coord
    x_mocap_sync_topic: x_mocap_sync
    x_coord_mocap_topic: x_coord_mocap
    x_coord_topic: x_coord          # coord input: their forward kinematics of the encoders
    joint_position_topic: joint_position  # PRArrayH, data = q13 q23 q33 q42 (m)
    ang_ots_topic: ang_ots_med      # PROTS out (six Omega, four OTS)
    for_jac_det_topic: for_jac_det_med  # PRFloatH out (det_jd)
    pr4dof_stop_topic: singularity_stop  # PRBoolH out (the stop flag)
    for_jac_topic: for_jac_med     # PRMatH dq/dX 4 x 4 row-major (their for_jac)
    for_jac_invT_topic: for_jac_invT_med  # PRMatH (dq/dX)^-T
    external_stop_topic: singularity_external_stop  # Bool for their external_stop; false only before the first judged input
    ok_topic: singularity_ok       # PRBoolH true = OK (their sing_pin sense)
    armed_topic: singularity/armed  # latched Bool (relative): true from the first judged input on
    max_repeated_poses: 10          # sync: stop after this many exactly repeated poses; 0 = off
