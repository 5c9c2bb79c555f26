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
# simulate: self-contact (the arms must not pass through each other) and the holding test: the gripper,
# held at its centre, actuates over a 15 mm ball of cork-like density 0.24 g/cm^3 under its centre
# square; the ball is then pulled away from the centre until it escapes. simulate.held_weight reports
# the largest weight held (frictionless contact: the grip holds only by geometry) and its ratio to the
# gripper's own weight (the paper's gripper weighs 0.48 g and lifts ~40x that), how far round the ball
# the sheet reaches (wrap_deg: a frictionless grip needs > 90) and the arms' summed pressing force (a
# friction mu could add at most mu times it). Here the held weight is 0: the arms, whose free curl
# radius is ~3 mm at full actuation, roll into tubes beside the centre square and reach ~65 deg round
# the ball (benchmarks/bench_shell.py --only holding).
# Mesh 1.6 mm (~1.6k triangles): with self-contact and the ball, 1.2 and 0.8 mm did not converge in 200
# Newton iterations.
simulate:
  mesh_size: 1.6
  self_contact: true
  obstacles: {sphere: [0, 0, -7.75, 7.5]}
  loads: {pin: [0, 0, 1.5]}
  ramp: {move: sphere, hold: [0, 0, 1.5], distance: 10.0, steps: 5, object_density: 0.24}
