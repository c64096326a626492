"""Scenarios: vehicle sources, the closed-loop runner, safety envelope, recording, metrics, CLI."""
