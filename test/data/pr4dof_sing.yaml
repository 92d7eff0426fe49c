# Test fixture in the layout of the builders' pr_bringup/config/sing.yaml (per robot:
# lmin_Ang_OTS {N: deg} and lmin_FJac {N: m^2}, the thresholds their launch files pass to their
# evaders; 0 = their evader off). The values are this project's own choices: one configuration
# with its own det_jd threshold (robot_3ups_rpu 3), and robot_5p all 0 (off), as theirs is.
ots:
  tol: 0.0000001
  iter: 30

robot_3ups_rpu:
  lmin_Ang_OTS: {0: 1.9, 1: 1.9, 2: 1.9, 3: 1.9, 4: 1.9, 5: 1.9, 6: 1.9, 7: 1.9, 8: 1.9}
  lmin_FJac: {0: 0.012, 1: 0.012, 2: 0.012, 3: 0.006, 4: 0.012, 5: 0.012, 6: 0.012, 7: 0.012,
              8: 0.012}

robot_5p:
  lmin_Ang_OTS: {0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0, 4: 0.0, 5: 0.0, 6: 0.0, 7: 0.0, 8: 0.0}
  lmin_FJac: {0: 0.0, 1: 0.0, 2: 0.0, 3: 0.0, 4: 0.0, 5: 0.0, 6: 0.0, 7: 0.0, 8: 0.0}
