"""A Session that outlives its server (as client/resumable_session.h in the C++
library). When the stream ends because its server drains (KIND_DRAINING,
then UNAVAILABLE) or the connection is lost, it opens the session again on the
next server of the list, seeded with the last frames received
(Seed.continue_frames: the motion goes on from where they end), with the style
in effect, what is left of a transition, the goal in effect and the timed
updates still ahead; frame indices and times go on where they left off.

    session = stylemotion.ResumableSession(
        ["10.0.0.1:50051", "10.0.0.2:50051"], model_id="default_hfcrbm",
        style={"march": 1})
    for response in session:  # `started` once, then frames and events
        ...
    session.resumes  # how many times it moved; session.server: where it is

Crowd characters are not resumed (one ResumableSession per character)."""

import collections
import threading
import time

import grpc

from stylemotion.channel import connect
from stylemotion.session import Session, open_request
from stylemotion.update_log import Update, UpdateLog
from stylemotion.v1 import animation_pb2 as pb
from stylemotion.v1 import animation_pb2_grpc as pb_grpc

SEED_FRAMES_KEPT = 64  # a model needs its ModelInfo.seed_frames of them
ROUND_PAUSE_SECONDS = 0.1  # between rounds over every server
WORTH_ANOTHER_SERVER = (grpc.StatusCode.UNAVAILABLE,
                        grpc.StatusCode.RESOURCE_EXHAUSTED,
                        grpc.StatusCode.DEADLINE_EXCEEDED,
                        grpc.StatusCode.ABORTED)


class ResumableSession:
    """Iterate it for SessionResponse messages, as a Session; it raises
    grpc.RpcError when the session ends in a way no server can resume (or
    after resume_deadline_seconds of servers refusing)."""

    def __init__(self, servers, open_timeout_seconds=2.0,
                 resume_deadline_seconds=10.0, connect_options=None,
                 **open_fields):
        if not servers:
            raise ValueError("servers is empty; name at least one")
        self.servers = list(servers)
        self._channels = [connect(s, **(connect_options or {}))
                          for s in self.servers]
        self._open_timeout = open_timeout_seconds
        self._resume_deadline = resume_deadline_seconds
        self._fields = dict(open_fields)
        self._want_exp_map = self._fields.pop("include_exp_map", False)
        self._lock = threading.Lock()
        self._log = UpdateLog()
        if self._fields.get("goal") is not None:  # answered like an update
            self._log.sent(Update(goal=self._fields["goal"]))
        self._seed = collections.deque(maxlen=SEED_FRAMES_KEPT)
        self._last_style = None
        self._next_index = self._offset = 0
        self._held = []  # updates asked for while switching
        self._plan_answers = {False: 0, True: 0}  # by is_goal, not passed on
        self._switching = self._draining = False
        self._paused = self._closed = self._cancelled = False
        self.resumes = 0
        self._current, self._responses, self._index, self.started = \
            self._open(0, open_request(include_exp_map=True, **self._fields),
                       [])
        self._fps = self.started.fps
        self._frame_limit = self.started.frame_limit
        self._stream = self._generate()

    @property
    def server(self):
        return self.servers[self._index]

    def close_channels(self):
        for channel in self._channels:
            channel.close()

    # Opening.

    def _open(self, first, request, plan):
        deadline = time.monotonic() + self._resume_deadline
        attempt = 0
        while True:
            index = (first + attempt) % len(self.servers)
            with self._lock:
                self._plan_answers = {
                    kind: sum(u.is_goal == kind for u in plan)
                    for kind in (False, True)}
            try:
                return self._open_on(index, request, plan)
            except grpc.FutureTimeoutError:
                error = None
            except grpc.RpcError as refused:
                if refused.code() not in WORTH_ANOTHER_SERVER:
                    raise
                error = refused
            if time.monotonic() >= deadline:
                if error is None:
                    raise TimeoutError(
                        f"no server of {self.servers} answered within "
                        f"{self._resume_deadline:g} s")
                raise error
            attempt += 1
            if attempt % len(self.servers) == 0:
                time.sleep(ROUND_PAUSE_SECONDS)

    def _open_on(self, index, request, plan):
        channel = self._channels[index]
        grpc.channel_ready_future(channel).result(timeout=self._open_timeout)
        session = Session(pb_grpc.AnimationServiceStub(channel), request)
        for update in plan:  # right behind the open
            self._send_to(session, self._next_index, update)
        responses = iter(session)
        first = next(responses)  # a refusal raises here
        if first.WhichOneof("response") != "started":
            raise RuntimeError("the server's first message is not `started`")
        return session, responses, index, first.started

    def _resume_request(self):
        fields = dict(self._fields, goal=None)
        if self._last_style is not None:
            fields["style"] = self._last_style
        if self._frame_limit:
            fields["frame_limit"] = self._frame_limit - self._next_index
        if fields.get("rng_seed") is not None:
            fields["rng_seed"] += self.resumes + 1
        request = open_request(include_exp_map=True, **fields)
        if len(self._seed) >= 2:
            for channels in self._seed:
                request.seed.frames.add(channels=channels)
            request.seed.continue_frames = True
        return request

    # Frames and events.

    def __iter__(self):
        return self._stream

    def _generate(self):
        yield pb.SessionResponse(started=self.started)
        while True:
            try:
                for response in self._responses:
                    kind = response.WhichOneof("response")
                    if kind == "frame":
                        self._deliver(response.frame)
                    elif kind == "event" and not self._on_event(
                            response.event):
                        continue  # a plan's answer, seen before
                    yield response
                return
            except grpc.RpcError as error:
                if not self._worth_resuming(error):
                    raise
                self._switch()

    def _deliver(self, frame):
        with self._lock:
            frame.index += self._offset
            frame.time_seconds = frame.index / self._fps
            self._seed.append(list(frame.exp_map))
            if not self._want_exp_map:
                frame.ClearField("exp_map")
            self._log.frame_received(frame.index, frame.goal_arrived)
            self._last_style = {w.style: w.weight for w in frame.style}
            self._next_index = frame.index + 1

    def _on_event(self, event):
        """Logs the answers; False for one to a plan's update."""
        with self._lock:
            event.frame_index += self._offset
            kind = event.kind
            goal_kinds = (pb.SessionEvent.KIND_GOAL_ACCEPTED,
                          pb.SessionEvent.KIND_GOAL_REJECTED)
            if kind == pb.SessionEvent.KIND_STYLE_UPDATED or kind in goal_kinds:
                is_goal = kind in goal_kinds
                if self._plan_answers[is_goal] > 0:
                    self._plan_answers[is_goal] -= 1
                    return False
            if kind == pb.SessionEvent.KIND_STYLE_UPDATED:
                self._log.style_applied(event.frame_index)
            elif kind == pb.SessionEvent.KIND_GOAL_ACCEPTED:
                self._log.goal_accepted(event.frame_index)
            elif kind == pb.SessionEvent.KIND_GOAL_REJECTED:
                self._log.goal_rejected()
            elif kind == pb.SessionEvent.KIND_DRAINING:
                self._draining = True  # move now, seeded with what came
                self._current.cancel()
            return True

    def _worth_resuming(self, error):
        with self._lock:
            lost = (error.code() == grpc.StatusCode.UNAVAILABLE or
                    (self._draining and
                     error.code() == grpc.StatusCode.CANCELLED))
            more = (not self._frame_limit or
                    self._next_index < self._frame_limit)
            return lost and more and not (self._closed or self._cancelled)

    def _switch(self):
        with self._lock:
            plan = self._log.plan_resume(self._next_index, self._fps)
            for update in plan:
                self._log.resent(update, self._next_index)
            request = self._resume_request()
            self._switching, self._draining = True, False
            first = (self._index + 1) % len(self.servers)
        current, responses, index, _ = self._open(first, request, plan)
        with self._lock:
            self._current, self._responses, self._index = \
                current, responses, index
            self._offset = self._next_index
            self._switching = False
            self.resumes += 1
            for update in self._held:
                self._send_locked(update)
            self._held = []
            if self._paused:
                current.pause()
            if self._cancelled:
                current.cancel()

    # Requests.

    def _send_locked(self, update):
        if self._switching:
            self._held.append(update)
            return
        self._send_to(self._current, self._offset, update)
        self._log.sent(update)

    @staticmethod
    def _send_to(session, first_index, update):
        """To a session whose frame 0 is first_index on this timeline."""
        at = update.at_frame - first_index if update.at_frame > first_index \
            else 0
        if update.is_goal:
            session.set_goal(update.goal, at_frame=at)
        else:
            session.set_style(update.weights, update.transition_seconds,
                              at_frame=at)

    def set_style(self, weights, transition_seconds=0.0, at_frame=0):
        """As Session.set_style; at_frame on this session's timeline."""
        with self._lock:
            self._send_locked(Update(weights=dict(weights),
                                     transition_seconds=transition_seconds,
                                     at_frame=at_frame))

    def set_goal(self, goal, at_frame=0):
        with self._lock:
            self._send_locked(Update(goal=goal, at_frame=at_frame))

    def pause(self):
        with self._lock:
            self._paused = True
            if not self._switching:
                self._current.pause()

    def resume(self):
        with self._lock:
            self._paused = False
            if not self._switching:
                self._current.resume()

    def close(self):
        with self._lock:
            self._closed = True
            if not self._switching:
                self._current.close()

    def cancel(self):
        with self._lock:
            self._cancelled = True
            if not self._switching:
                self._current.cancel()
