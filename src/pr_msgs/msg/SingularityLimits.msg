# Stop limits in force in the monitor (paper sec. 4.2: experimentally calibrated limits).

# Stop when |det_jd| falls below this value (dimensionless, det(dq/dX) in SI units).
float64 det_jd_limit
# Stop when the smallest Omega_ij falls below this angle (degrees).
float64 omega_limit_deg
# WARN band above each limit, as a fraction of the limit (0.2 = warn below 1.2 * limit).
float64 warn_margin
# Assembly mode the monitor locked on at start: +1 or -1 (sign of det_jd), 0 before it is known.
int8 assembly_mode_sign
