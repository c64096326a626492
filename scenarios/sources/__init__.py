"""Vehicle motion sources: lap files in several formats and synthetic manoeuvres."""
