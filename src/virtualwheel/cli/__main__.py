"""``python -m virtualwheel.cli``: how mpirun starts the ranks of a run (:mod:`..runs`)."""

from . import main

main()
