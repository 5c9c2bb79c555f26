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
# held at its centre, actuates over a 10 mm ball of cork-like density 0.24 g/cm^3 under its centre
# square; the ball is then pulled away until the force holding it has fallen below half its peak. The
# heat lamp warms one face more than the other (SI: lamp 30 deg from vertical), so the actuation differs
# through the thickness: actuation_gradient -0.2 puts the ball-side face's stimulus 10 % above the
# mid-surface's and the top's 10 % below, and all four arms hang down round the ball, a claw (with no
# gradient some arms curl up and some down). ramp.friction 1.0 is of order that of a rubbery sheet on
# cork; the paper gives none. simulate.held_weight reports the largest weight held, its ratio to the
# gripper's own weight (the paper's 0.48 g gripper lifts ~40x that), how far round the ball the sheet
# reaches (wrap_deg) and the pressing force. Mesh 0.8 mm: the held weight is within 4 % of the 0.6 and
# 0.5 mm meshes' (benchmarks/bench_shell.py --only holding_mesh); coarser meshes curl the arms into
# other shapes. Six stimulus steps let the arms settle on the ball on the way.
simulate:
  mesh_size: 0.8
  load_steps: 6
  max_newton: 400
  actuation_gradient: -0.2
  self_contact: true
  obstacles: {sphere: [0, 0, -5.25, 5.0]}
  loads: {pin: [0, 0, 1.5]}
  ramp: {move: sphere, hold: [0, 0, 1.5], distance: 1.5, steps: 12, stop_below: 0.5, object_density: 0.24, friction: 1.0}
