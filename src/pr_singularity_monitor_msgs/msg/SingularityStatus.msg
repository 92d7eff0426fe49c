# Type II singularity indices of the 3UPS+RPU robot for one judged sample, and the stop decision.
# Published once per mocap pose (pose_source both / mocap) or once per joint state (pose_source
# encoders); header.stamp is that input's stamp, header.frame_id the robot base frame O_f
# (REP 103: x forward, z up; metres, radians unless a name says _deg). A rejected input gives a
# status with NaN values, stop = true and the reason.

uint8 LEVEL_OK=0
uint8 LEVEL_WARN=1
uint8 LEVEL_STOP=2

# Reason bit flags (several may be set at once).
uint32 REASON_NONE=0
uint32 REASON_DET_BELOW_LIMIT=1
uint32 REASON_OMEGA_BELOW_LIMIT=2
uint32 REASON_AC_POINT=4
uint32 REASON_ASSEMBLY_MODE=8
uint32 REASON_STALE_INPUT=16
uint32 REASON_BAD_INPUT=32
uint32 REASON_NO_DATA=64
uint32 REASON_IK_MISMATCH=128
uint32 REASON_OUT_OF_WORKSPACE=256
uint32 REASON_LATCHED=512
# WARN, not a stop: time_to_limit_s is below the monitor's prediction_horizon_s.
uint32 REASON_PREDICTED=1024

# Where the index fields (pose, q, det_jd, omega_deg, ...) come from.
uint8 SOURCE_MOCAP=1
uint8 SOURCE_ENCODERS=2

std_msgs/Header header

# det(dq/dX) = det(J_I^-1 J_D), signed (sign = assembly mode), dimensionless in SI units.
float64 det_jd
# det(J_D) of eq. (16) in SI units (m, rad), signed.
float64 det_jd_raw
# Omega_ij (degrees, acute angle between OTS axes) in pair order 12, 13, 14, 23, 24, 34.
float64[6] omega_deg
# Limbs (1-based) of the pair with the smallest Omega.
uint8[2] dominant_pair
# Smallest of omega_deg (degrees).
float64 omega_min_deg
# |v*_i - v*_j| of the dominant pair's normalised OTS linear parts (m/rad).
float64 linear_gap
# Pose used: x_m (m), z_m (m), theta (rad), psi (rad).
float64[4] pose
# Actuator lengths used: q13, q23, q33, q42 (m).
float64[4] q
# max |q_IK(pose) - q_encoders| (m); NaN when no joint state was available.
float64 ik_residual

# SOURCE_MOCAP: the fields above are the mocap pose's; SOURCE_ENCODERS: the encoder-tracked pose's.
uint8 source
# The encoder-tracked pose (the forward-kinematics branch followed by Newton from the joint
# states) at the joint state this sample was paired with, and its indices. NaN where it is not
# known yet or not judged (pose_source mocap judges only the mocap pose).
float64[4] encoder_pose
float64 encoder_det_jd
float64 encoder_omega_min_deg
# Age of the input when it was judged: node clock minus header.stamp (s); NaN when rejected
# before its stamp was read.
float64 age

# Approaching the limits (docs/approach.md). r = min(|det_jd| / det_jd_limit,
# omega_min_deg / omega_limit_deg), the worse of the mocap and encoder poses where both are judged.
# speed_scale = clip((r - 1) / warn_margin, 0, 1), 0 whenever stop is true: a velocity factor for
# the controller (also on /singularity/speed_scale).
float64 speed_scale
# Seconds until r reaches 1 at the current rate of change of r (least squares over the monitor's
# velocity_window_s); +inf when r is not falling, 0 when r <= 1, NaN with too few samples.
float64 time_to_limit_s
# Unit direction in actuator space (dq13, dq23, dq33, dq42) along which r grows fastest: the
# way out. NaN where dq/dX is singular.
float64[4] escape_q

# Decision: LEVEL_* constant, latched stop flag, this sample's reason bit flags (LATCHED when
# the stop is held by an earlier event), every reason latched since the last reset, and text.
uint8 level
bool stop
uint32 reason
uint32 latched_reason
string reason_text

# Limits in force when this sample was judged.
SingularityLimits limits
