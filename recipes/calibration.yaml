# SI "3D printing of LCE", Fig. S calibration: a grid of linear (monodomain) samples on one slide.
# Columns vary the print speed, rows the line separation, and each block of rows is printed after
# its own priming (priming line + cleaning zig-zag) of a different size. Pick the sample with
# repeatable, well-aligned lines (crossed polarisers) and copy its feed / separation / priming into
# the pattern recipes. Only the gcode stage runs: no director or toolpath is needed.
# No fold is designed, so the recipe has no fold block.
name: calibration
material: {preset: toluene}
stages: [gcode]
print:
  line_width: 0.2            # W of the M221 flow model (extrusion per mm stays fixed)
  first_layer_height: 0.125
  layer_height: 0.1
gcode:
  temperature: 80
  uv_percent: 40
  origin: [20, 30]           # lower-left corner of the first sample on the slide area
  bed: [200, 200]
  calibration:
    enabled: true
    feeds: [200, 230, 260, 290, 320]        # mm/min, one per column
    separations: [0.15, 0.2, 0.25]          # mm, one per row
    prime_pulses: [40000, 45000, 50000]     # pulses at gcode.prime_rate, one per block of rows
    length: 15                              # mm, along the lines
    width: 3                                # mm, across the lines
    gap: 3                                  # mm between samples
    layers: 1
