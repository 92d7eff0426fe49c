"""The benchmark: our code against baselines measured in the same run (see docs/performance.md)."""
