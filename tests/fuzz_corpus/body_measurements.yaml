# garmentgen measurements of bodies/mean/body.obj (cm, degrees)
# leg_circ: right thigh
body:
  arm_length: 51.0907
  arm_pose_angle: 45.9094
  armscye_depth: 13.5265
  back_width: 42.8787
  bum_points: 17.9087
  bust: 94.9703
  bust_line: 23.7301
  bust_points: 18.0279
  crotch_hip_diff: 6.79641
  head_l: 24.506
  height: 169.017
  hip_back_width: 52.2369
  hip_inclination: 12.9349
  hips: 100.658
  hips_line: 20.5426
  leg_circ: 58.1339
  neck_w: 18.0001
  shoulder_incl: 24.1643
  shoulder_w: 34.5455
  underbust: 85.5574
  vert_bust_line: 20.3836
  waist: 80.5526
  waist_back_width: 35.1254
  waist_line: 38.4228
  waist_over_bust_line: 41.0956
  wrist: 16.4299
