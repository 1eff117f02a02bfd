"""Frontal closed loop: constrained double stance and single stance on the step machine."""
