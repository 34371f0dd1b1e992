"""Speed benchmarks, written to results/: one harness, one module per task."""
