# The builders' (pr_4dof) stamped matrix, wire-compatible with their pr_msgs/PRMatH.
std_msgs/Header header                  # stamp of the sample; the lab puts an iteration counter in frame_id
builtin_interfaces/Time init_time      # when the producing node received its input
builtin_interfaces/Time current_time   # when it published this message

uint32 rows
uint32 cols

float64[<=140] data
