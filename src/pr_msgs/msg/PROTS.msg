# The builders' (pr_4dof) OTS message, wire-compatible with their pr_msgs/PROTS (ang_ots_med):
# the six Omega_ij and the four Output Twist Screws.
std_msgs/Header header                  # stamp of the sample; the lab puts an iteration counter in frame_id
builtin_interfaces/Time init_time      # when the producing node received its input
builtin_interfaces/Time current_time   # when it published this message

float64[6] ots_ang   # Omega_ij (deg), pairs 12 13 14 23 24 34

pr_msgs/PRMat ots    # the four OTS
