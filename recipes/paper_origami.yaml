# Curved-fold origami (extrinsic): complementary annuli, seam radius 40.5 mm, joined flat; a right-angle fold.
# Paper model of the SI ("Curved Folds on Paper Models"): 0.25 mm craft paper, seam 127.2 mm (a half circle).
name: paper_origami
fold:
  length: 127.2
  flanks:
    - {shape: annulus, seam: outer, radius: 40.5, width: 13}
    - {shape: annulus, seam: inner, radius: 40.5, width: 13}
  hinge: {model: free}
  thickness: 0.25
material: {preset: paper}
state: {fold_angle_deg: -90}
stages: [shape, paper]
