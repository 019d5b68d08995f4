"""Golden values of a not-a-knot cubic spline from SciPy (independent reference).

Run: python not_a_knot_golden.py > not_a_knot_golden.json
"""
import json
import numpy as np
from scipy.interpolate import CubicSpline

x = [0.0, 0.4, 1.1, 1.5, 2.6, 3.0, 4.2]
y = [0.3, -1.2, 0.8, 2.5, -0.7, 0.1, 1.9]
t = [-0.3, 0.0, 0.2, 0.75, 1.3, 2.0, 2.9, 3.5, 4.2, 4.6]
s = CubicSpline(x, y, bc_type="not-a-knot")
print(json.dumps({
    "x": x, "y": y, "t": t,
    "value": s(t).tolist(), "d1": s(t, 1).tolist(), "d2": s(t, 2).tolist(),
    "source": "scipy.interpolate.CubicSpline(bc_type='not-a-knot')",
}, indent=1))
