"""Frontal run-time laws: the switched single/double-stance control of Fig. 12-18."""
