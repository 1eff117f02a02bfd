"""report.html: one self-contained page a therapist reads (a picture of results, no matplotlib).

``view`` turns a run's columns into a ``ReportView`` (the stick figure from the model's forward
kinematics, clinical angles, torques against the motors, the ZMP margin); ``sources`` reads an
existing output folder into one; ``page`` writes the HTML (inline SVG, CSS and a small script).
"""

from exotraj.plots.report.page import render_page
from exotraj.plots.report.sources import view_from_folder
from exotraj.plots.report.view import GateRow, ReportView, build_view

__all__ = ["GateRow", "ReportView", "build_view", "render_page", "view_from_folder"]
