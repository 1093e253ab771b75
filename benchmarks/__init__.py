"""Benchmarks: each compares glidecore against a plain baseline measured in the same run (ratios, not seconds)."""
