"""The output folders of the commands (``run``, ``press``, ``measure``, ``compare``):
above the library, they turn its results into files and figures."""
