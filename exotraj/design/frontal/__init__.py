"""Frontal design: the single-stance extended system of Fig. 12 and its pipeline."""
