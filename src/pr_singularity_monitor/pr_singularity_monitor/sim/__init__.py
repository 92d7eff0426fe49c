"""Synthetic trajectories and bags. Everything here is simulated, never a real recording."""
