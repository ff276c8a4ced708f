"""Layer 0 helpers used by every layer: argument validation and atomic file output."""
