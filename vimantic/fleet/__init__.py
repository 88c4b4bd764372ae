"""The fleet: which robots are connected to which map, over which transport, and how to reach them."""

from vimantic.fleet.dispatch import dispatch
from vimantic.fleet.registry import Fleet, GoalSender, RobotLink

__all__ = ["Fleet", "GoalSender", "RobotLink", "dispatch"]
