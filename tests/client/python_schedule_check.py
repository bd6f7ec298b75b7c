"""stylemotion.ScheduledStyles without a server: the rules it shares with the C++
ScheduledStyleSender (client/style_sender.h). Exits 1 on a failure."""

import sys

import stylemotion


class Frame:
    def __init__(self, index, fps):
        self.index, self.time_seconds = index, index / fps


class Recorder:
    def __init__(self):
        self.sent = []

    def set_style(self, weights, transition, at_frame):
        self.sent.append((weights, transition, at_frame))


def main():
    fps = 30
    keys = [(0, {"march": 1}, 0), (1.5, {"sadwalk": 1}, 0.5),
            (3.01, {"march": 1}, 0), (9.99, {"shywalk": 1}, 0)]
    schedule = stylemotion.ScheduledStyles(keys, fps, frame_limit=300,
                                           lead_seconds=1.0)
    session = Recorder()
    dropped = []
    for i in range(300):
        for key, at_frame, sent in schedule.on_frame(session, Frame(i, fps)):
            if not sent:
                dropped.append(at_frame)
    failures = []
    # Keys timed to the first frame at or after them; the key on the last
    # frame (9.99 s -> frame 300, the limit) is dropped, as a bake ignores it.
    if session.sent != [({"sadwalk": 1}, 0.5, 45), ({"march": 1}, 0, 91)]:
        failures.append(f"sent {session.sent}")
    if dropped != [300]:
        failures.append(f"dropped {dropped}")
    if not schedule.done():
        failures.append("not done")
    try:
        stylemotion.ScheduledStyles([(1, {}, 0), (0.5, {}, 0)], fps)
        failures.append("out-of-order keys accepted")
    except ValueError:
        pass
    print("schedule: " + ("; ".join(failures) if failures else "ok"))
    return 1 if failures else 0


sys.exit(main())
