#!/usr/bin/env python3
"""An agent-architecture client of StyleMotion, on the `stylemotion` package.

An agent opens one session and changes the walk's style whenever its emotional
state changes, and walks where its plan takes it; the motion follows smoothly,
without a new session:

  python3 -m venv --system-site-packages /tmp/sm && \
    /tmp/sm/bin/pip install --no-build-isolation client/python
  /tmp/sm/bin/python client/python/examples/agent.py --server=127.0.0.1:50051 \
    --mood 0:normalwalk=1 --mood 4:sadwalk=0.6,normalwalk=0.4 --mood 8:march=1 \
    --waypoint=0,4 --waypoint=3,7 --seconds=30

Each --mood is SECONDS:STYLE=WEIGHT,...: the agent's state from that time on
(of the stream's clock, frame time). The agent knows its plan --lead seconds
ahead (as an agent knows when its next line of speech starts) and sends each
change that early, timed to its frame (StyleUpdate.at_frame); it lands exactly
on that frame as long as the server has not generated the frame yet. Each
--waypoint X,Z is a ground point (Unity coordinates, metres) walked to in turn:
the next goal is sent on the frame that reached the last one (Frame.goal_arrived).
At the last one the agent stops and stands (LocomotionGoal.stop_on_arrival;
--walk_on keeps walking instead).

With --server=A,B,C the session resumes on the next server when its own drains
(SIGTERM) or is lost (stylemotion.ResumableSession): the walk, its mood and its
course go on from the frames it had.

It prints one line a second (weights in effect, root position, what the walk
does), the frame on which each mood first showed, each waypoint's arrival and
where it stood, each resume, in real time the largest gap between frames, and exits 0 only when every mood reached the frames, every
waypoint was reached and it stands at the last, 1 when not, 2 on a usage error
and 3 on a gRPC error.
"""

import argparse
import math
import sys
import time

import grpc
import stylemotion
from stylemotion.v1 import animation_pb2 as pb


def parse_mood(text):
    """'4:sadwalk=0.6,normalwalk=0.4' -> (4.0, {'sadwalk': 0.6, ...})."""
    seconds, sep, weights = text.partition(":")
    if not sep:
        raise ValueError(f"'{text}' is not SECONDS:STYLE=WEIGHT,...")
    return float(seconds), stylemotion.parse_weights(weights)


def parse_waypoint(text):
    """'3,7' -> (3.0, 7.0): a ground point (Unity x, z)."""
    x, sep, z = text.partition(",")
    try:
        point = (float(x), float(z))
    except ValueError:
        point = None
    if not sep or point is None or not all(map(math.isfinite, point)):
        raise ValueError(f"--waypoint '{text}' is not X,Z (two finite numbers)")
    return point


def waypoint_goal(waypoints, i, stop_at_end):
    """The goal of waypoint i; with stop_at_end the last one stands there."""
    x, z = waypoints[i]
    last = i + 1 == len(waypoints)
    return stylemotion.walk_to(x, 0, z, stop_on_arrival=stop_at_end and last)


class Agent:
    """What the agent plans and what it has seen happen."""

    def __init__(self, moods, waypoints, lead, transition, fps, stop_at_end):
        self.moods, self.waypoints = moods, waypoints
        self.stop_at_end = stop_at_end and bool(waypoints)
        self.standing_at = None  # distance (m) to the last point, once standing
        self.schedule = stylemotion.ScheduledStyles(
            [(t, w, transition) for t, w in moods], fps, lead_seconds=lead)
        self.transition = transition
        self.reached = [False] * len(moods)
        self.first_shown = [None] * len(moods)
        self.requested = []  # at_frame of each timed update not yet acknowledged
        self.arrived = 0

    def on_event(self, session, event):
        if event.kind == pb.SessionEvent.KIND_STYLE_UPDATED:
            applied = event.frame_index
            print(f"  style update accepted, from frame {applied}")
            wanted = self.requested.pop(0) if self.requested else applied
            if applied != wanted:
                print(f"  (late: frame {wanted} was already generated; "
                      f"a longer --lead would have caught it)")
        elif event.kind == pb.SessionEvent.KIND_GOAL_REJECTED:
            print(f"  goal rejected: {event.message}")
        elif event.kind == pb.SessionEvent.KIND_STOPPED:
            print(f"  stopped: {event.message}")

    def on_frame(self, session, frame, fps):
        # Frames, unlike events, are never dropped: follow the course by them.
        if frame.goal_arrived and self.arrived < len(self.waypoints):
            self.arrived += 1
            print(f"  waypoint {self.arrived} reached at frame {frame.index}")
            if self.arrived < len(self.waypoints):
                session.set_goal(
                    waypoint_goal(self.waypoints, self.arrived, self.stop_at_end))
        if (self.stop_at_end and self.standing_at is None and
                self.arrived == len(self.waypoints) and
                frame.locomotion == pb.Frame.LOCOMOTION_STANDING):
            x, z = self.waypoints[-1]
            p = frame.root_position
            self.standing_at = math.hypot(p.x - x, p.z - z)
            print(f"  standing from frame {frame.index}, "
                  f"{self.standing_at:.2f} m from the last waypoint")
        current = max(i for i, (t, _) in enumerate(self.moods)
                      if t <= frame.time_seconds)
        if stylemotion.weights_match(frame, self.moods[current][1]):
            self.reached[current] = True
        for i, (_, weights) in enumerate(self.moods):
            if (self.first_shown[i] is None and
                    stylemotion.weights_match(frame, weights)):
                self.first_shown[i] = frame.index
        if frame.index % round(fps) == 0:
            weights = ", ".join(f"{w.style}={w.weight:.2f}" for w in frame.style)
            p = frame.root_position
            doing = pb.Frame.Locomotion.Name(frame.locomotion)
            print(f"t={frame.time_seconds:5.2f}s  {weights:<40} "
                  f"root=({p.x:+.2f}, {p.y:+.2f}, {p.z:+.2f}) "
                  f"{doing.removeprefix('LOCOMOTION_').lower()}")
        # The next changes within the lead: sent now, timed to their frames.
        for (at_seconds, weights, _), at_frame, _ in self.schedule.on_frame(
                session, frame):
            print(f"  mood -> {weights} at {at_seconds:g} s, frame {at_frame} "
                  f"(ramp {self.transition:g} s)")
            self.requested.append(at_frame)


def open_session(args, servers, style, goal):
    """The session and a function closing its channels. With more than one
    server it resumes on the next when its server drains or is lost."""
    connect_options = dict(
        tls=args.tls, ca_file=args.tls_ca_file, cert_file=args.tls_cert_file,
        key_file=args.tls_key_file, server_name=args.tls_server_name)
    fields = dict(
        model_id=args.model, style=style,
        pacing=(pb.PACING_AS_FAST_AS_READ if args.fast else pb.PACING_REAL_TIME),
        coordinates=pb.COORDINATE_SYSTEM_UNITY, rng_seed=args.seed, goal=goal)
    if len(servers) > 1:
        session = stylemotion.ResumableSession(
            servers, connect_options=connect_options, **fields)
        return session, session.close_channels
    channel = stylemotion.connect(servers[0], **connect_options)
    session = stylemotion.Session.open(
        channel, timeout_seconds=args.seconds + 30, **fields)
    return session, channel.close


def grpc_failure(error):
    if isinstance(error, grpc.RpcError):
        print(f"stylemotion: {error.code().name}: {error.details()}",
              file=sys.stderr)
    else:
        print(f"stylemotion: {error}", file=sys.stderr)
    return 3


def run(args):
    moods = sorted((parse_mood(m) for m in args.mood), key=lambda m: m[0])
    if not moods or moods[0][0] != 0:
        raise ValueError("the first --mood must start at 0")
    if not args.lead > 0:
        raise ValueError(f"--lead must be > 0 (got {args.lead:g})")
    waypoints = [parse_waypoint(w) for w in args.waypoint or []]
    servers = [s.strip() for s in args.server.split(",") if s.strip()]
    stop_at_end = not args.walk_on
    goal = waypoint_goal(waypoints, 0, stop_at_end) if waypoints else None
    agent, frames, resumes, gap, last_arrival = None, 0, 0, 0.0, None
    try:
        session, close_channels = open_session(args, servers, moods[0][1], goal)
    except (grpc.RpcError, TimeoutError) as error:
        return grpc_failure(error)
    try:
        for response in session:
            kind = response.WhichOneof("response")
            if kind == "started":
                fps = response.started.fps
                agent = Agent(moods, waypoints, args.lead, args.transition, fps,
                              stop_at_end)
                print(f"started session {response.started.session_id} on "
                      f"{response.started.model_id} at {fps:g} fps, "
                      f"{len(response.started.skeleton.joints)} joints")
            elif kind == "event":
                agent.on_event(session, response.event)
            else:
                frames += 1
                now = time.monotonic()
                if last_arrival is not None:
                    gap = max(gap, now - last_arrival)
                last_arrival = now
                if getattr(session, "resumes", 0) != resumes:
                    resumes = session.resumes
                    print(f"  resumed on {session.server} from frame "
                          f"{response.frame.index}")
                agent.on_frame(session, response.frame, fps)
                if response.frame.time_seconds + 1 / fps >= args.seconds:
                    session.close()
                    break
        for _ in session:  # read on to the end of the call, for its status
            pass
    except grpc.RpcError as error:
        return grpc_failure(error)
    finally:
        close_channels()
    if agent is None:
        print("stylemotion: the session did not start", file=sys.stderr)
        return 3
    for (at_seconds, weights), shown in zip(moods, agent.first_shown):
        where = "never" if shown is None else f"first in frame {shown}"
        print(f"mood at {at_seconds:g} s {weights}: {where}")
    print(f"{frames} frames; moods reached: {sum(agent.reached)} of {len(moods)}")
    if not args.fast:
        print(f"largest gap between frames: {gap * 1e3:.0f} ms")
    if waypoints:
        print(f"waypoints reached: {agent.arrived} of {len(waypoints)}")
    stood = not agent.stop_at_end or agent.standing_at is not None
    if agent.stop_at_end:
        print("standing at the last waypoint" if stood else
              "not standing at the end")
    return 0 if all(agent.reached) and agent.arrived == len(waypoints) and \
        stood else 1


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="An agent that walks in the style of its mood.")
    parser.add_argument("--server", default="127.0.0.1:50051",
                        help="HOST:PORT, or a comma-separated list: the "
                             "session then resumes on the next server when "
                             "its own drains or is lost")
    parser.add_argument("--model", default="default_hfcrbm")
    parser.add_argument("--mood", action="append", required=True,
                        help="SECONDS:STYLE=WEIGHT,... (repeat; first at 0)")
    parser.add_argument("--waypoint", action="append",
                        help="X,Z: a ground point to walk to (repeat: in turn)")
    parser.add_argument("--walk_on", action="store_true",
                        help="walk on past the last waypoint instead of "
                             "stopping there")
    parser.add_argument("--seconds", type=float, default=12.0,
                        help="how long to walk (stream time)")
    parser.add_argument("--transition", type=float, default=1.0,
                        help="seconds over which a new mood ramps in")
    parser.add_argument("--lead", type=float, default=1.0,
                        help="seconds ahead that the agent sends a change")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--fast", action="store_true",
                        help="as fast as read instead of real time")
    parser.add_argument("--tls", action="store_true",
                        help="connect with TLS, trusting the system's CA roots")
    parser.add_argument("--tls_ca_file", default="",
                        help="PEM CA certificates to check the server against")
    parser.add_argument("--tls_cert_file", default="",
                        help="PEM client certificate (mutual TLS)")
    parser.add_argument("--tls_key_file", default="",
                        help="PEM private key of --tls_cert_file")
    parser.add_argument("--tls_server_name", default="",
                        help="the name the server's certificate must carry, "
                             "when it is not the host in --server")
    args = parser.parse_args(argv)
    try:
        return run(args)
    except ValueError as error:
        print(f"agent: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
