"""Offline analysis of recordings: smoothing, indices over a recording, calibration, reports."""
