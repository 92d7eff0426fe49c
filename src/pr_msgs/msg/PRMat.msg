# The builders' (pr_4dof) matrix, wire-compatible with their pr_msgs/PRMat: rows x cols values,
# row-major, at most 140.
uint32 rows
uint32 cols

float64[<=140] data
