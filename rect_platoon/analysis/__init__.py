"""Analysis of recorded runs: loading and checking, the paper's figures, animation, reports.

Everything here reads the CSV schema of :mod:`rect_platoon.recording`, so it works on any
backend's runs and on old run folders. matplotlib is imported only inside the drawing
functions.
"""

from .measures import distance_representative, tracking_errors
from .runs import Run, RunFolderError, load_run

__all__ = ["Run", "RunFolderError", "distance_representative", "load_run", "tracking_errors"]
