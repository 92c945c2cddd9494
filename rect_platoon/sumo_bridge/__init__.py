"""The bridge to SUMO, in parts that follow one step of the plug-in.

- :mod:`.api`: SUMO itself, the only module that imports libsumo or traci: starting it, its
  failures, the libsumo watchdog.
- :mod:`.conventions`: SUMO's poses (front bumper, compass degrees) and the core's (centre,
  radians counter-clockwise from +x), converted both ways; reading and writing poses.
- :mod:`.obstacles`: other vehicles, persons and polygons as the core's obstacles.
- :mod:`.route`: a route's geometry, the formation along it, and the traffic rules its
  reference keeps.
- :mod:`.platoon`: :class:`Platoon`, the plug-in a user calls after every ``simulationStep``.

Every public name is importable from here: ``from rect_platoon.sumo_bridge import Platoon``.
"""

from .api import (
    PREFLIGHT_TIMEOUT_S,
    TRACI_LABEL,
    VAR_ANGLE,
    VAR_POSITION,
    StepListener,
    StepWatchdog,
    SumoError,
    abandon,
    is_libsumo,
    start,
    sumo_binary,
    sumo_errors,
    sumo_exceptions,
    sumo_failure,
)
from .conventions import (
    INVALID_M,
    centre_to_front,
    front_to_centre,
    heading_rad_to_sumo_angle_deg,
    read_poses,
    read_sizes,
    sumo_angle_deg_to_heading_rad,
    write_poses,
)
from .obstacles import SCENARIO_POLYGON_PREFIX, Surroundings, rectangle_of_polygon
from .platoon import OWNER_PARAMETER, Event, Platoon
from .route import (
    STOP_STATES,
    YieldingReference,
    link_state,
    longest_route,
    net_file,
    path_formation_for,
    route_path,
)

__all__ = [
    "INVALID_M",
    "OWNER_PARAMETER",
    "PREFLIGHT_TIMEOUT_S",
    "SCENARIO_POLYGON_PREFIX",
    "STOP_STATES",
    "TRACI_LABEL",
    "VAR_ANGLE",
    "VAR_POSITION",
    "Event",
    "Platoon",
    "StepListener",
    "StepWatchdog",
    "SumoError",
    "Surroundings",
    "YieldingReference",
    "abandon",
    "centre_to_front",
    "front_to_centre",
    "heading_rad_to_sumo_angle_deg",
    "is_libsumo",
    "link_state",
    "longest_route",
    "net_file",
    "path_formation_for",
    "read_poses",
    "read_sizes",
    "rectangle_of_polygon",
    "route_path",
    "start",
    "sumo_angle_deg_to_heading_rad",
    "sumo_binary",
    "sumo_errors",
    "sumo_exceptions",
    "sumo_failure",
    "write_poses",
]
