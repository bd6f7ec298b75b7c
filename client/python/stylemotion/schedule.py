"""A style schedule sent to a live session as its frames arrive, each key
timed to its frame (StyleUpdate.at_frame), so the server applies it exactly
where a bake of the same schedule would: the Python form of the C++ library's
ScheduledStyleSender (client/style_sender.h), with the same rules.

Per frame received: keys whose time is within `lead_seconds` of the frame's are
sent with at_frame = the first frame at or after the key; at most
`max_in_flight` keys wait on the server at once (it refuses more than 16); a key
on or after the session's last frame is not sent (the server would refuse it),
as a bake ignores it."""

import math


def frame_of_key(at_seconds, fps):
    """The first frame at or after `at_seconds` (as the server maps bake keys),
    never frame 0 for a key after the start."""
    return max(1 if at_seconds > 0 else 0,
               math.ceil(min(at_seconds * fps, 1e15) - 1e-6))


class ScheduledStyles:
    def __init__(self, keys, fps, frame_limit=0, lead_seconds=1.0,
                 max_in_flight=8):
        """`keys`: (at_seconds, {style: weight}, transition_seconds) in
        increasing time order; the one at 0 is the opening style and is not
        sent. `frame_limit` 0: no limit."""
        times = [k[0] for k in keys]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError("schedule keys must be in increasing time order")
        self._keys = [k for k in keys if k[0] > 0]
        self._fps, self._limit = fps, frame_limit
        self._lead, self._max_in_flight = lead_seconds, max_in_flight
        self._next = 0
        self._in_flight = []  # at_frame of keys sent, not yet applied

    def on_frame(self, session, frame):
        """Sends the keys now due; returns [(key, at_frame, sent)]: sent is
        False for a key on or after the last frame (dropped)."""
        self._in_flight = [f for f in self._in_flight if f > frame.index]
        done = []
        while (self._next < len(self._keys) and
               len(self._in_flight) < self._max_in_flight and
               self._keys[self._next][0] <= frame.time_seconds + self._lead):
            at_seconds, weights, transition = self._keys[self._next]
            at_frame = frame_of_key(at_seconds, self._fps)
            if self._limit and at_frame >= self._limit:
                done.append((self._keys[self._next], at_frame, False))
            else:
                session.set_style(weights, transition, at_frame)
                self._in_flight.append(at_frame)
                done.append((self._keys[self._next], at_frame, True))
            self._next += 1
        return done

    def done(self):
        return self._next == len(self._keys)
