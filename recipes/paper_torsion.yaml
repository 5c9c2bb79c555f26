# Torsion example (paper Fig. 4C, SI "Curved Folds on Paper Models"): a strip whose seam has non-uniform
# geodesic curvature joined to an annulus of uniform kappa_g = 1/40.5 mm. Inhomogeneous and asymmetric,
# so its fold line is not a plane curve in equilibrium.
name: paper_torsion
fold:
  length: 127.2
  flanks:
    - {shape: curve, kappa_g: "(1/40.5) * (1 + 0.4 * sin(pi * l / L))", width: 13}
    - {shape: annulus, seam: outer, radius: 40.5, width: 13}
  hinge: {model: free}
  thickness: 0.25
material: {preset: paper}
state: {mode: equilibrium}   # free hinge: flank bending only; the fold line comes out with torsion
stages: [shape, paper]
