# LCE strip that actuates into an A- intrinsically curved fold (paper Fig. 5C, SI sec. 4).
# Two 5 mm strips (arc pattern psi_c = 1/2 arccos(2y/w - 1) and its pairing), 30 mm long,
# swollen in toluene (lambda_par 0.9, lambda_perp 2.4); 4 printed layers of 0.2 mm lines.
name: lce_a_minus
fold:
  lce: {pattern: A-, width: 5.0}
  length: 30.0
  thickness: 0.4
material: {preset: toluene}
print: {layers: 4, line_width: 0.2}
director: {grid: 0.05}
toolpath: {method: evenly_spaced}   # the Jobard-Lefer front: overlap 3.0 % vs 10.8 % for the interface method here (bench_toolpath)
stages: [director, toolpath, gcode, shape]
