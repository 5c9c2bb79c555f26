# LCE Gaussian gripper (paper Fig. 7): a cross of 4 arms, 12 mm wide, 48 mm tip to tip. Each arm is a
# uniaxial middle strip (4 mm, director across the arm) between two Gauss-flat 4 mm arc strips whose
# outer edges meet it: two strong A+ folds per arm. Centre: a uniaxial square whose director (45 deg)
# bisects the neighbouring arms' middle directors, joined to each arm along a curved root that bisects
# the centre and arm directors at every point (metric compatible). centre: mitre instead continues the
# arms into the centre and cuts them along the diagonals. Thermal actuation (heat lamp).
name: lce_gripper
fold:
  lce: {pattern: gripper, arms: 4, arm_width: 12.0, span: 48.0, width: 4.0, arm_fold: A+, centre: square}
  length: 48.0
  thickness: 0.4
material: {preset: thermal}
print: {layers: 4, line_width: 0.2}
director: {grid: 0.1}
stages: [director, toolpath, gcode, simulate]
simulate: {mesh_size: 0.8}   # ~5k triangles
