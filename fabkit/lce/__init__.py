"""LCE design: director patterns, the actuated metric and director-following print paths."""
