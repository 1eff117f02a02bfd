"""Sagittal design: responses, stiffness families and posture schedules."""
