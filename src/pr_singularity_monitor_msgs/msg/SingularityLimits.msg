# Stop limits in force in the monitor (paper sec. 4.2: experimentally calibrated limits).

# Stop when |det_jd| falls below this value (m^2, det(dq/dX) in SI units; belongs to one build).
float64 det_jd_limit
# Stop when the smallest Omega_ij falls below this angle (degrees).
float64 omega_limit_deg
# The Omega limit of each pair in force (deg), pairs 12 13 14 23 24 34; 0 = pair not judged.
float64[6] omega_limits_deg
# WARN band above each limit, as a fraction of the limit (0.2 = warn below 1.2 * limit).
float64 warn_margin
# Assembly mode the monitor locked on at start: +1 or -1 (sign of det_jd), 0 before it is known.
int8 assembly_mode_sign
