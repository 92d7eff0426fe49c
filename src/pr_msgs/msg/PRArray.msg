# The builders' (pr_4dof) four-vector, wire-compatible with their pr_msgs/PRArray: a pose
# (x m, z m, theta rad, psi rad) or the actuator lengths (q13 q23 q33 q42, m), no header.
float64[4] data
