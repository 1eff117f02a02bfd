"""Frontal figures."""
