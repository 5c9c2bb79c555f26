# Symmetric positive (S+): two annuli of outer radius 40.5 mm, inner 27.5 mm, taped on their outer arcs.
# Paper model of the SI ("Curved Folds on Paper Models"): 0.25 mm craft paper, seam 127.2 mm (a half circle).
name: paper_s_plus
fold:
  length: 127.2
  flanks:
    - {shape: annulus, seam: outer, radius: 40.5, width: 13}
    - {shape: annulus, seam: outer, radius: 40.5, width: 13}
  hinge: {model: free}
  thickness: 0.25
material: {preset: paper}
state: {kappa: 0.035}
stages: [shape, paper]
