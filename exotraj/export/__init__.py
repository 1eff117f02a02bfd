"""Writing results: atomic output folders, OpenSim .mot/.sto files, plan files."""

from exotraj.export.atomic import atomic_directory
from exotraj.export.opensim import read_opensim_table, write_opensim_table

__all__ = ["atomic_directory", "read_opensim_table", "write_opensim_table"]
