# SI sec. 5 ridge relaxation case: R0 = 2, t = 0.01, alpha1 = alpha2 = 0.3 pi, flank length 1, mu = 1.
# The ridge stage reads only the `ridge` section. The fold block is the matching homogeneous fold:
# |kappa| = 1/R0 = 0.5, kappa_g = |kappa| cos(54 deg) = 0.29389 on both flanks (annuli of radius
# 3.40260 seamed on their outer arcs), seam length 2 pi R0 = 12.566 (one turn of the ridge).
name: si_ridge
fold:
  length: 12.566
  flanks:
    - {shape: annulus, seam: outer, radius: 3.40260, width: 1.0}
    - {shape: annulus, seam: outer, radius: 3.40260, width: 1.0}
  hinge: {model: lce}
  thickness: 0.01
state: {kappa: 0.5}
stages: [ridge]
ridge: {method: fem, radius: 2.0, thickness: 0.01, alpha_deg: [54, 54], flank_length: 1.0,
        shear_modulus: 1.0, nodes: 200}
