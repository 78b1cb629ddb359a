"""File formats, knowing no stage: atomic writes, npz archives, tables and JSON, VTK
for ParaView, LAMMPS/LIGGGHTS dumps and data files. The stages' states as files are
in :mod:`virtualwheel.states`, the commands' output folders in
:mod:`virtualwheel.outputs`."""
