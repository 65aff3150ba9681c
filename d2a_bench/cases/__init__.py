"""Benchmark cases on disk: the d2a format, the baselines' input formats, and export."""
