"""openin-bench."""
