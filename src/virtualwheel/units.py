"""Unit conversions at the edges. SI inside the code; the paper's units in reports."""

MM = 1.0e-3
"""One millimetre in metres."""
CM = 1.0e-2
"""One centimetre in metres."""
UM = 1.0e-6
"""One micrometre in metres."""
PSI = 6894.757
"""One pound-force per square inch in pascals (docs/model.md)."""
N_PER_MM2 = 1.0e6
"""One N/mm² in pascals (= 1 MPa)."""
STANDARD_GRAVITY = 9.81
"""Gravitational acceleration, m/s² (docs/model.md §4)."""
MINUTE = 60.0
"""One minute in seconds."""
HOUR = 3600.0
"""One hour in seconds."""
