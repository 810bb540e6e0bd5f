"""Perception: depth -> cloud -> table plane -> regions -> bricks -> states."""
