"""Sagittal figures."""
