"""Writing results: output folders that own only what they write (``output_folder``), OpenSim
.mot/.sto files, plan files."""

from exotraj.export.opensim import read_opensim_table, write_opensim_table

__all__ = ["read_opensim_table", "write_opensim_table"]
