"""Flat paper pieces of an ICF: outlines (exact arcs), hinge ticks, end marks, labels, sheet layout."""
