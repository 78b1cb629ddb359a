"""virtualwheel: a virtual vitrified grinding wheel."""
__version__ = "0.1.0"
