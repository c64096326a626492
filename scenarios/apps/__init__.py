"""The applications on top of the closed loop: the command line, run, compare, bench."""
