"""Scripts that make data or measure (not installed; run from the source tree)."""
