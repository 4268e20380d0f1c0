"""Benchmarks (``make bench``): speed targets as ratios against baselines measured in the same run."""
