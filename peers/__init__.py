"""Renderers that live outside the suite and use only its public interface
(`benchmarks.renderers`, README "Validating your renderer"): what a user's renderer looks
like, and the published methods the suite validates beside its own.

- `peers.weak_field`: the shortest honest example, first-order weak-field bending in NumPy."""
