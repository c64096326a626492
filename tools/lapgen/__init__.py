"""Generator of the embedded default lap: a quasi-steady-state minimum-time lap of a sports
car on a Calabogie-like road course (``python -m tools.lapgen``; see README.md)."""
