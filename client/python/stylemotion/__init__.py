"""Python client of the StyleMotion animation server.

    import stylemotion
    with stylemotion.connect("127.0.0.1:50051") as channel:  # token="..."
        session = stylemotion.Session.open(
            channel, model_id="default_hfcrbm", style={"march": 1},
            goal=stylemotion.walk_to(0, 0, 4))
        for response in session:
            ...  # started, then frames and events
        session.set_style({"sadwalk": 1}, transition_seconds=1)
        session.set_goal(stylemotion.walk_along(1, 0, 0), at_frame=120)
        # Crowds: more characters on the same stream, steered by id.
        session.add_character("npc1", model_id="default_hfcrbm",
                              style={"sadwalk": 1}, rng_seed=7)
        session.set_style({"march": 1}, character_id="npc1")

`stylemotion.ResumableSession` is a Session over a list of servers that goes
on on the next one when its server drains or is lost (resumable.py).
`stylemotion.aio.AsyncSession` is the same as Session for asyncio. The protocol's messages
are `stylemotion.v1.animation_pb2` (generated when the package is built).
"""

from stylemotion.channel import connect
from stylemotion.goals import start, stop, walk_along, walk_on, walk_to
from stylemotion.resumable import ResumableSession
from stylemotion.schedule import ScheduledStyles, frame_of_key
from stylemotion.session import Session, open_request
from stylemotion.weights import normalised, parse_weights, weights_match

__all__ = ["ResumableSession", "ScheduledStyles", "Session", "connect", "frame_of_key", "normalised", "open_request", "parse_weights",
           "start", "stop", "walk_along", "walk_on", "walk_to", "weights_match"]
