"""Sagittal closed loop: the triple inverted pendulum with the patient and the 2-DOF loops."""
