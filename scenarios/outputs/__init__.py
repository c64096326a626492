"""What a run writes: the trace, the rerun recording, the metrics and the report."""
