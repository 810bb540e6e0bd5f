"""Benchmarks that print figures (`bt-clutter bench NAME`); speed lives here, not in timed tests."""
