"""A blocking Session stream: requests go in through a queue, responses come
out of the iterator.

gRPC Python takes a bidi stream's requests from an iterator, which it reads on
its own thread; the queue lets the caller send style changes and goals while
it reads frames on another."""

import queue
import threading

from stylemotion.v1 import animation_pb2 as pb
from stylemotion.v1 import animation_pb2_grpc as pb_grpc


def open_request(model_id, style, mode=pb.INTERPOLATION_MODE_MULTI_PATH,
                 pacing=pb.PACING_REAL_TIME,
                 coordinates=pb.COORDINATE_SYSTEM_NATIVE, rng_seed=None,
                 frame_limit=0, goal=None, **fields):
    """An OpenSession message; `style` is {style: weight}, `fields` any other
    OpenSession field (gibbs_iterations=10, raw_motion=True, ...)."""
    request = pb.OpenSession(model_id=model_id, mode=mode, pacing=pacing,
                             coordinates=coordinates, frame_limit=frame_limit,
                             **fields)
    for name, weight in style.items():
        request.style.add(style=name, weight=weight)
    if rng_seed is not None:
        request.rng_seed.value = rng_seed
    if goal is not None:
        request.goal.CopyFrom(goal)
    return request


def style_request(weights, transition_seconds=0.0, at_frame=0,
                  character_id=""):
    update = pb.StyleUpdate(transition_seconds=transition_seconds,
                            at_frame=at_frame, character_id=character_id)
    for name, weight in weights.items():
        update.style.add(style=name, weight=weight)
    return pb.SessionRequest(style=update)


def goal_request(goal, at_frame=0, character_id=""):
    return pb.SessionRequest(goal=pb.GoalUpdate(goal=goal, at_frame=at_frame,
                                                character_id=character_id))


def add_character_request(character_id, **open_fields):
    """Crowds: another character on the stream, with open_request(**fields)
    (its own model, style, seed, goal; the stream's pacing)."""
    return pb.SessionRequest(add_character=pb.AddCharacter(
        character_id=character_id, open=open_request(**open_fields)))


def remove_character_request(character_id):
    return pb.SessionRequest(remove_character=pb.RemoveCharacter(
        character_id=character_id))


def control_request(action):
    return pb.SessionRequest(control=pb.Control(action=action))


class Session:
    """One Session stream. Iterate it for SessionResponse messages: `started`,
    then frames and events; it raises grpc.RpcError when the call fails."""

    _HALF_CLOSE = object()

    def __init__(self, stub, request, timeout_seconds=None):
        self._requests = queue.Queue()
        self._requests.put(pb.SessionRequest(open=request))
        self._responses = stub.Session(self._request_iterator(),
                                       timeout=timeout_seconds)
        self._lock = threading.Lock()
        self._closed = False

    @classmethod
    def open(cls, channel, timeout_seconds=None, **open_fields):
        """Opens a session on `channel` with open_request(**open_fields)."""
        stub = pb_grpc.AnimationServiceStub(channel)
        return cls(stub, open_request(**open_fields), timeout_seconds)

    def _request_iterator(self):
        while True:
            request = self._requests.get()
            if request is self._HALF_CLOSE:
                return
            yield request

    def set_style(self, weights, transition_seconds=0.0, at_frame=0,
                  character_id=""):
        """New style weights ({style: weight}), ramped over transition_seconds,
        from the next frame generated or, with at_frame > 0, from exactly that
        frame (the update waits in the session until then). `character_id`:
        a crowd character's ("" the stream's own session)."""
        self._send(style_request(weights, transition_seconds, at_frame,
                                 character_id))

    def set_goal(self, goal, at_frame=0, character_id=""):
        """A locomotion goal (stylemotion.walk_to, walk_along, walk_on), timed
        like set_style. KIND_GOAL_ACCEPTED, then KIND_GOAL_ARRIVED for a
        point; KIND_GOAL_REJECTED for a bad goal (the session goes on)."""
        self._send(goal_request(goal, at_frame, character_id))

    def add_character(self, character_id, **open_fields):
        """Crowds: another character on this stream, a session of its own
        (open_request(**open_fields)). Its `started`, frames and events carry
        its character_id; a refusal is a KIND_CHARACTER_REJECTED event."""
        self._send(add_character_request(character_id, **open_fields))

    def remove_character(self, character_id):
        """Ends a character (KIND_CHARACTER_ENDED); the stream goes on."""
        self._send(remove_character_request(character_id))

    def pause(self):
        self._send(control_request(pb.Control.ACTION_PAUSE))

    def resume(self):
        self._send(control_request(pb.Control.ACTION_RESUME))

    def close(self):
        """Asks the server to end the session with OK after the queued
        frames."""
        self._send(control_request(pb.Control.ACTION_CLOSE))
        with self._lock:
            self._closed = True
            self._requests.put(self._HALF_CLOSE)

    def cancel(self):
        self._responses.cancel()

    def _send(self, request):
        with self._lock:
            if not self._closed:
                self._requests.put(request)

    def __iter__(self):
        return iter(self._responses)
