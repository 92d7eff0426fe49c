"""Fault injection for replays (inject) and the fault cases measured through the monitor (cases)."""
