"""Whitted: the command line. Argument parsing, progress and exit codes; the work is elsewhere."""
__version__ = "0.1.0"
