# The builders' (pr_4dof) motion-capture sample, wire-compatible with their pr_msgs/PRMocap
# (x_coord_mocap).
std_msgs/Header header                  # stamp of the sample; the lab puts an iteration counter in frame_id
builtin_interfaces/Time init_time      # when the producing node received its input
builtin_interfaces/Time current_time   # when it published this message

pr_msgs/PRArray x_coord  # robot coordinates x, z (m), theta, psi (rad) from the mocap
float64 error            # model vs mocap disagreement
float64 latency          # mocap communication latency
