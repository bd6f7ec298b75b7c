"""Locomotion goals, in the session's coordinates (only the ground-plane
components count): walk to a point (then walk on, or stop there), along a
direction, clear the goal and walk on, stop and stand, start again. A bad goal
gets a KIND_GOAL_REJECTED event; the session goes on. Stops need a model with
standing poses (SessionStarted.can_stop)."""

from stylemotion.v1 import animation_pb2 as pb


def walk_to(x, y, z, arrival_radius_metres=0.0, max_turn_degrees_per_second=0.0,
            stop_on_arrival=False):
    """Walk to the point; KIND_GOAL_ARRIVED within the radius (0: 0.25 m), or
    with stop_on_arrival on the first frame standing there. The turn rate 0 is
    the server's 60 deg/s."""
    return pb.LocomotionGoal(
        walk_to=pb.Vec3(x=x, y=y, z=z),
        arrival_radius_metres=arrival_radius_metres,
        max_turn_degrees_per_second=max_turn_degrees_per_second,
        stop_on_arrival=stop_on_arrival)


def walk_along(x, y, z, max_turn_degrees_per_second=0.0):
    """Walk along the ground direction (x, y, z)."""
    return pb.LocomotionGoal(
        walk_along=pb.Vec3(x=x, y=y, z=z),
        max_turn_degrees_per_second=max_turn_degrees_per_second)


def walk_on():
    """Clear the goal: hold the heading the walk has now."""
    return pb.LocomotionGoal(walk_on=True)


def stop():
    """Slow down over about two steps and stand (KIND_STOPPED)."""
    return pb.LocomotionGoal(stop=True)


def start():
    """Step off from standing into the walk (KIND_STARTED at its pace)."""
    return pb.LocomotionGoal(start=True)
