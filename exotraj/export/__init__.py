"""Writing results: output folders that own only what they write (``output_folder``), OpenSim
.mot/.sto files, plan files."""

from exotraj.export.opensim import read_opensim_table, write_opensim_table
from exotraj.export.output_folder import output_folder, prepare_output

__all__ = ["output_folder", "prepare_output", "read_opensim_table", "write_opensim_table"]
