"""Benchmark studies and the helpers they share, as one package: a study runs from the
repository root as `python -m bench.<study> [--quick]` (what `make bench` does), and the
tests import the helpers they check as `bench.<module>`."""
