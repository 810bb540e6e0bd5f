"""Manipulation primitives: one module each, grid and pybullet implementations."""
