"""Grinding with the virtual wheel: the wheel's cutting grains (``wheel``), their
paths through the workpiece (``kinematics``) and the ground surface's roughness."""
