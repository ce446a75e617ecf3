"""Versions that recorded data and trained checkpoints carry, so stale ones are recognised."""

# Bump when the simulator's physics or synthesis changes what it outputs.
SIM_VERSION = "1"
