"""Sagittal run-time laws: the primary 2-DOF loop, the postural loop, the estimator, the
inhibitor."""
