"""The stages' states as files: pressed snapshots (``snapshot``), fired and dressed
bodies (``stages``), beds as LAMMPS/LIGGGHTS frames (``frames``) and measured
surfaces from instruments' files (``topography``). Above the stages, whose types
they read and write; below the pipeline and the commands. The formats themselves
(atomic writes, npz, tables, VTK, LAMMPS files) are in :mod:`virtualwheel.io`."""
