"""Simulated worlds: the pybullet tabletop with a Panda, the grid world, scenes."""
