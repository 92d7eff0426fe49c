# Geometry of the 3UPS+RPU knee-rehabilitation robot (paper Table 1). SI units: metres, degrees
# for the angles named *_deg. Load another build of the same architecture with
# Robot.from_yaml(path) or the `--geometry` option of the command-line tools.
name: upv-3ups-rpu-table1
base:
  R1: 0.4           # |O_f A0| along -X_F (m)
  R2: 0.4           # |O_f B0| (m)
  R3: 0.4           # |O_f C0| (m)
  beta_FB_deg: 90.0 # B0 angle, counter-clockwise from X_F (deg)
  beta_FC_deg: 45.0 # C0 angle, clockwise from X_F (deg)
  ds: 0.15          # |O_f D0| along +X_F, limb 4's R joint (m)
platform:
  Rm1: 0.3          # |O_m A1| along -X_M (m)
  Rm2: 0.3          # |O_m B1| (m)
  Rm3: 0.3          # |O_m C1| (m)
  beta_MB_deg: 50.0 # B1 angle, counter-clockwise from X_M (deg)
  beta_MC_deg: 90.0 # C1 angle, clockwise from X_M (deg)
# Workspace and actuator strokes used to call a pose reachable (project convention: the paper
# gives no strokes; these bounds hold every trajectory of Tables 2-4 with margin).
limits:
  q_min: [0.45, 0.45, 0.45, 0.45]   # q13, q23, q33, q42 shortest length (m)
  q_max: [1.10, 1.10, 1.10, 1.10]   # longest length (m)
  z_min: 0.05                       # lowest platform height z_m (m)
  theta_max_deg: 60.0               # |theta| bound (deg)
  psi_max_deg: 90.0                 # |psi| bound (deg)
