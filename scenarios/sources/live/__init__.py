"""Live vehicle sources: telemetry packets over UDP, their validation, and the causal target."""
