# Inverse design, mode lce: the printed strip width of an S+ LCE fold (4 layers, 0.4 mm,
# swollen in toluene) whose equilibrium fold line curls to kappa = 0.2 /mm (radius 5 mm). The width comes
# from inverting the homogeneous LCE equilibrium law exactly; design.yaml is the printing recipe.
name: design_lce
design:
  target: {kappa: 0.2}
  mode: lce
fold:
  lce: {pattern: S+, width: 5.0}
  length: 30.0
  thickness: 0.4
material: {preset: toluene}
print: {layers: 4, line_width: 0.2}
stages: [design]
