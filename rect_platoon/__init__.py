"""rect_platoon: formation control of rectangular agents (Nguyen, La, Le, Jafari 2016)."""

from .core.controller import Command, FormationController
from .core.formations import Formation
from .core.model import Agents, ControlParams, Obstacles

__all__ = ["Agents", "Command", "ControlParams", "Formation", "FormationController", "Obstacles"]
