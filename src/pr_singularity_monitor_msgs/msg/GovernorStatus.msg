# The singularity governor's state, one per reference sample (pr_singularity_monitor governor).
std_msgs/Header header                  # the reference sample's stamp and frame_id

uint8 FOLLOWING=0                       # the command IS the reference
uint8 DEVIATING=1                       # the reference would break the margin: nearest admissible command
uint8 REJOINING=2                       # the reference is admissible again: returning at bounded speed
uint8 HOLDING=3                         # the last admissible command (or where the robot is) is held
uint8 mode
string reason                           # why it deviates or holds; empty while following

float64 deviation_m                     # max |q_command - q_reference| over the four actuators (m)
float64 r_reference                     # min over the judged indices of index / limit, reference
float64 r_command                       # the same for the command (1 = at the stop limit)
float64 margin                          # the margin kept above r = 1 (NaN: far from every limit)
bool reference_safe                     # the unmodified reference is above the limits (their sing_pin)
bool monitor_ok                         # the monitor is heard and its stop is released
float64[4] q_reference                  # q13 q23 q33 q42 (m)
float64[4] q_command
