# The builders' (pr_4dof) stamped number, wire-compatible with their pr_msgs/PRFloatH
# (for_jac_det_med: det(dq/dX), our det_jd).
std_msgs/Header header                  # stamp of the sample; the lab puts an iteration counter in frame_id
builtin_interfaces/Time init_time      # when the producing node received its input
builtin_interfaces/Time current_time   # when it published this message

float64 data
