"""Bond clipping, the earlier 2D rule kept for comparison: its options, its stepping (``rule``), its kernel."""
