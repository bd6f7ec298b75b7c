"""Locomotion goals, in the session's coordinates (only the ground-plane
components count): walk to a point (then walk on), along a direction, or clear
the goal and walk on. A bad goal gets a KIND_GOAL_REJECTED event; the session
goes on."""

from stylemotion.v1 import animation_pb2 as pb


def walk_to(x, y, z, arrival_radius_metres=0.0, max_turn_degrees_per_second=0.0):
    """Walk to the point; KIND_GOAL_ARRIVED within the radius (0: 0.25 m).
    The turn rate 0 is the server's 60 deg/s."""
    return pb.LocomotionGoal(
        walk_to=pb.Vec3(x=x, y=y, z=z),
        arrival_radius_metres=arrival_radius_metres,
        max_turn_degrees_per_second=max_turn_degrees_per_second)


def walk_along(x, y, z, max_turn_degrees_per_second=0.0):
    """Walk along the ground direction (x, y, z)."""
    return pb.LocomotionGoal(
        walk_along=pb.Vec3(x=x, y=y, z=z),
        max_turn_degrees_per_second=max_turn_degrees_per_second)


def walk_on():
    """Clear the goal: hold the heading the walk has now."""
    return pb.LocomotionGoal(walk_on=True)
