# Inverse design: paper pieces whose curved fold traces a circular helix of radius 30 mm and
# pitch 50 mm over 120 mm at a fold angle of 100 deg (isometric, exact). Writes design.yaml, the forward
# recipe of the designed pieces; `fabkit run` it for the cut files.
name: design_helix
design:
  target:
    helix: {radius: 30, pitch: 50, length: 120}
  mode: isometric
  fold_angle_deg: 100
  widths: [8, 8]
stages: [design]
