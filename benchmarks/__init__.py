"""Benchmarks and the harness (issue 4). Speed goals live here, never in unit tests."""
