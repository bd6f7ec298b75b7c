"""The stylemotion package's crowd calls against a real server: one stream,
two characters added (one with a goal), a style change by character id, one
character removed mid-stream, a duplicate id refused. Prints 'crowd: ...' and
exits 1 on any failure.
  python_crowd_check.py HOST:PORT"""

import sys

import stylemotion
from stylemotion.v1 import animation_pb2 as pb

FRAMES = 150  # the stream's own session: 5 s at 30 fps


def main(server):
    failures = []
    with stylemotion.connect(server) as channel:
        session = stylemotion.Session.open(
            channel, timeout_seconds=60, model_id="default_hfcrbm",
            style={"normalwalk": 1}, pacing=pb.PACING_AS_FAST_AS_READ,
            rng_seed=1, frame_limit=FRAMES, gibbs_iterations=10)
        session.add_character("npc1", model_id="default_hfcrbm",
                              style={"sadwalk": 1}, rng_seed=2,
                              gibbs_iterations=10)
        session.add_character("npc2", model_id="default_hfcrbm",
                              style={"march": 1}, rng_seed=3,
                              gibbs_iterations=10,
                              goal=stylemotion.walk_to(0, 0, 3))
        session.add_character("npc1", model_id="default_hfcrbm",
                              style={"march": 1})  # the id is in use
        started, frames, events = set(), {}, []
        styled = removed = False
        march_frames_of_npc1 = 0
        for response in session:
            kind = response.WhichOneof("response")
            if kind == "started":
                started.add(response.started.character_id)
            elif kind == "event":
                events.append((response.event.character_id,
                               response.event.kind, response.event.message))
            elif kind == "frame":
                who = response.frame.character_id
                frames[who] = frames.get(who, 0) + 1
                if who == "npc1" and frames[who] == 30 and not styled:
                    session.set_style({"march": 1}, character_id="npc1")
                    styled = True
                if who == "npc1" and any(w.style == "march" and w.weight > 0.99
                                         for w in response.frame.style):
                    march_frames_of_npc1 += 1
                if who == "npc2" and frames[who] == 60 and not removed:
                    session.remove_character("npc2")
                    removed = True
        kinds = {(who, kind) for who, kind, _ in events}
        print(f"crowd: started {sorted(started)}, frames {frames}")
        if started != {"", "npc1", "npc2"}:
            failures.append(f"started {sorted(started)}")
        # npc1 streams until the stream's own session ends it (it started a
        # few frames later).
        if frames.get("") != FRAMES or frames.get("npc1", 0) < FRAMES - 30:
            failures.append(f"frames {frames}")
        if not 60 <= frames.get("npc2", 0) < FRAMES - 20:
            failures.append(f"npc2 was not removed near frame 60: {frames}")
        if march_frames_of_npc1 == 0:
            failures.append("npc1 never walked in march after its style update")
        if ("npc2", pb.SessionEvent.KIND_GOAL_ACCEPTED) not in kinds:
            failures.append("npc2's goal was not accepted")
        if ("npc2", pb.SessionEvent.KIND_CHARACTER_ENDED) not in kinds:
            failures.append("no KIND_CHARACTER_ENDED for npc2")
        rejected = [m for who, kind, m in events
                    if who == "npc1" and
                    kind == pb.SessionEvent.KIND_CHARACTER_REJECTED]
        if not rejected or "ALREADY_EXISTS" not in rejected[0] and \
                "in use" not in rejected[0]:
            failures.append(f"the duplicate npc1 was not refused: {rejected}")
        else:
            print(f"crowd: duplicate refused: {rejected[0]}")
    for failure in failures:
        print(f"crowd: FAIL {failure}")
    return 1 if failures else 0


sys.exit(main(sys.argv[1]))
