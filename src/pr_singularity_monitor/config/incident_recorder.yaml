# Parameters of the incident recorder (`ros2 run pr_singularity_monitor incident_recorder
# --ros-args --params-file share/pr_singularity_monitor/config/incident_recorder.yaml`).
# Keyed "/**": applies to this node under any namespace or node name (-r __ns:=/robot1);
# topic names are relative, so the namespace moves them too.
/**:
  ros__parameters:
    incident_dir: ""                # "" = $ROS_HOME/pr_singularity_monitor/incidents
    incident_pre_s: 5.0             # kept before each stop (s)
    incident_post_s: 2.0            # kept after each stop (s)
    incident_max_mb: 500.0          # all incidents together; the oldest go first (the newest stays)
    stop_publish_rate_hz: 20.0      # the monitor's: the stop subscription's deadline is 2 periods
    diagnostics_period_s: 1.0       # the recorder's /diagnostics (incidents written, lost)
    record:                         # TOPIC=package/msg/Type; singularity/stop is required
      - mocap/platform/pose=geometry_msgs/msg/PoseStamped
      - joint_states=sensor_msgs/msg/JointState
      - singularity/status=pr_singularity_monitor_msgs/msg/SingularityStatus
      - singularity/stop=std_msgs/msg/Bool
      - singularity/speed_scale=std_msgs/msg/Float64
      - /diagnostics=diagnostic_msgs/msg/DiagnosticArray  # absolute, as diagnostic_updater
