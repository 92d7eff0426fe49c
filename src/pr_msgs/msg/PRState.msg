# The builders' (pr_4dof) robot state, wire-compatible with their pr_msgs/PRState.
std_msgs/Header header                  # stamp of the sample; the lab puts an iteration counter in frame_id
builtin_interfaces/Time init_time      # when the producing node received its input
builtin_interfaces/Time current_time   # when it published this message

pr_msgs/PRArray q      # actuator lengths (m)
pr_msgs/PRArray q_vel  # actuator velocities (m/s)
