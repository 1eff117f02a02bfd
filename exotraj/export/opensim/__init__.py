"""OpenSim files: .mot/.sto tables, motions solved for a stock or given model, ground reactions.

``table`` writes and reads the tables; ``model`` reads an ``.osim`` model's kinematics,
``kinematics`` is its forward kinematics, ``mapping`` maps exotraj's joints onto the model's
coordinates (signs read from the model), ``solve`` is the per-frame inverse kinematics that keeps
the stance feet on their footplates, ``motion`` writes the ``.mot`` and ``grf`` the ground
reactions (``grf.mot``, ``external_loads.xml``).
"""

from exotraj.export.opensim.table import read_opensim_table, write_opensim_table

__all__ = ["read_opensim_table", "write_opensim_table"]
