# Parameters of the dashboard node (`ros2 run pr_singularity_monitor dashboard --ros-args
# --params-file share/pr_singularity_monitor/config/dashboard.yaml`). docs/dashboard.md.
# Keyed "/**": applies to this node under any namespace or node name (-r __ns:=/robot1);
# topic names are relative, so the namespace moves them too.
/**:
  ros__parameters:
    host: 127.0.0.1                 # this computer only; another address exposes the page (WARN)
    allowed_hosts: ""               # extra Host header names, comma-separated (reverse proxy)
    port: 8080
    allow_reset: false              # true: the page's reset button works, with the token
    token_file: ""                  # "" = $ROS_HOME/pr_singularity_monitor/dashboard_token (0600)
    stale_after_s: 0.5              # NO DATA when no status came, or it is stamped, this long ago (s)
    stop_publish_rate_hz: 20.0      # the monitor's: the stop subscription's deadline is 2 periods
    incident_dir: ""                # "" = $ROS_HOME/pr_singularity_monitor/incidents
