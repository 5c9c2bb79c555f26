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
# square; the ball is then pulled 1.5 mm away from the centre (the grip peaks at 0.75 mm). The heat lamp
# warms one face more than the other (SI: lamp 30 deg from vertical, black-painted sheet), so the
# actuation differs through the thickness: actuation_gradient -0.2 takes the ball-side (bottom) face's
# stimulus 10 % above the mid-surface's and the top's 10 % below, and all four arms hang down round the
# ball: a claw (without the gradient, at -0.05 and at +0.2 some arms go up and some down; at -0.1 all four
# go up: benchmarks/bench_shell.py --only holding; a free strip curls towards its more actuated face). The
# arms, whose free curl radius is ~3.3 mm at full actuation, roll into tubes round the top of the ball
# and reach ~83 deg round it, short of the 90 deg a frictionless grip needs (frictionless, the ball is
# pushed out: 0 g held). ramp.friction 1.0: Coulomb friction of a rubbery sheet on cork, of order 1 (the
# paper gives none; with 0.5 the grip holds ~0.1 g). simulate.held_weight reports the largest weight held
# and its ratio to the gripper's own weight (the paper's gripper weighs 0.48 g and lifts ~40x that),
# wrap_deg and the arms' summed pressing force.
# Mesh 1.6 mm (~1.6k triangles) keeps director + simulate within a minute; the arms closing on the ball
# take ~200 Newton iterations in the last load step, hence max_newton 400. The held weight is not mesh
# converged: 0.52 g here, >= 0.43 g at 1.2 mm (still rising at 1.5 mm) and 0.14 g at 0.8 mm (pulled 3 mm).
# -0.2 at full actuation asks 1.1x the full strain of the bottom face. Partial actuation (simulate.stimulus
# < 1) holds less here (bench_shell --only holding): the free curl radius grows slowly as the stimulus drops
# (3.4 mm at 1, 4.3 at 0.7, 6.5 at 0.35, 9.9 at 0.25) and with -0.2 the arms go to mixed sides; a stronger
# gradient (s 0.6-0.8 with -0.5 or -1, faces within full strain) takes all four down, wraps 85-97 deg with
# 2.5-4x the pressing force, but pushes the ball out harder: no frictionless hold, at mu 0.5 at most 0.17 g
# (here 0.12 g), at mu 1 0.22-0.53 g on this mesh (here 0.52 g: the held weight plateaus near 1x the own
# weight; the ball touches only 4-6 nodes at 1.6 mm); s 0.6, -1 on a 12 mm ball holds 0.42 g at 1.6 mm but
# 0.17 g at 1.2 mm (here 0.43 g at 1.2 mm).
simulate:
  mesh_size: 1.6
  max_newton: 400
  actuation_gradient: -0.2
  self_contact: true
  obstacles: {sphere: [0, 0, -7.75, 7.5]}
  loads: {pin: [0, 0, 1.5]}
  ramp: {move: sphere, hold: [0, 0, 1.5], distance: 1.5, steps: 6, object_density: 0.24, friction: 1.0}
