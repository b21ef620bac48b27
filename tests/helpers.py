"""Shared test geometry."""

import numpy as np


def double_support(x0=0.0, y_sep=0.11):
    """8 sole corners of Model I's feet (0.10 x 0.15 m soles, ankles at x0, 5 cm in front of
    the heels), feet ``y_sep`` apart."""
    pts = []
    for y in (y_sep / 2, -y_sep / 2):
        for dx, dy in ((0.10, 0.05), (0.10, -0.05), (-0.05, -0.05), (-0.05, 0.05)):
            pts.append([x0 + dx, y + dy, 0.0])
    return np.array(pts)
