# Parameters of the singularity governor (`ros2 run pr_singularity_monitor governor --ros-args
# --params-file share/pr_singularity_monitor/config/governor.yaml`). docs/governor.md.
# Keyed "/**": applies to this node under any namespace or node name (-r __ns:=/robot1);
# topic names are relative, so the namespace moves them too. The limits MUST be the monitor's.
/**:
  ros__parameters:
    input_profile: pr4dof           # pr4dof: ref_pose -> ref_pose_mod; ros2_control: reference/commands -> commands
    joint_names: [q13, q23, q33, q42]   # ros2_control: joint_states names of limbs 1..4
    # command_joints: [q42, q13, q23, q33]  # ros2_control: the arrays' order (unset = joint_names)
    x_coord_topic: x_coord          # pr4dof: measured pose (x z theta psi): the assembly mode at the start; "" = off
    geometry_file: ""               # "" = shipped Table 1 geometry (strokes: import-geometry's q_lim)
    initial_pose: [0.0, 0.70, 0.0, 0.0] # x z theta psi (m, rad): the assembly mode to keep
    det_jd_limit: 0.015             # the monitor's (m^2)
    omega_limit_deg: 1.80           # the monitor's (deg)
    core: compiled                  # the step: compiled (C++) or python (the same numbers)
    max_speed_m_s: 0.05             # modified commands (their references: 20 mm/s)
    max_accel_m_s2: 4.0             # modified commands (their references: 3 m/s^2 at worst)
    period_s: 0.01                  # the reference's period (their controller's 10 ms)
    band: 0.10                      # rejoin only when r_ref >= 1 + margin + band
    margin_floor: 0.03              # least margin in r
    k_noise: 4.5                    # mocap noise margin (standard deviations, white)
    k_clearance: 3.0                # joint-play margin (standard deviations, slow)
    noise_m: 0.0001                 # mocap, 1 sigma, x and z (m)
    noise_deg: 0.05                 # mocap, 1 sigma, theta and psi (deg)
    clearance_sigma_m: 0.0002       # joint play, 1 sigma, actuator space (m)
    stroke_margin_m: 0.002          # inside the strokes by this (m)
    reach_m: 0.03                   # hold instead of chasing farther than this (m)
    max_sign_changes_per_s: 2       # per actuator, of the deviation
    max_jump_m: 0.008               # a reference moving more in one sample is caught up with (m)
    reference_timeout_s: 0.05       # no reference this long: hold, republish (s); output deadline 2x
    max_reference_age_s: 0.0        # 0 = stamps not judged
    measurement_timeout_s: 0.1      # older encoders are not used (s)
    stop_publish_rate_hz: 20.0      # the monitor's
    require_monitor: true           # hold while no monitor is heard
