"""What a resumed session must be told to go on as the one it replaces (as
client/update_log.h in the C++ library): every style and goal update sent to
the current server, on the client's frame timeline, with the server's answers;
at a switch, the plan of what to send the next server."""

import dataclasses

from stylemotion.v1 import animation_pb2 as pb

PRUNE_ABOVE = 32


@dataclasses.dataclass
class Update:
    """A style update (weights, transition_seconds) or a goal, applying from
    at_frame on the client's timeline (0: the next frame)."""
    weights: dict = None
    transition_seconds: float = 0.0
    goal: pb.LocomotionGoal = None
    at_frame: int = 0

    @property
    def is_goal(self):
        return self.goal is not None


@dataclasses.dataclass
class _Entry:
    update: Update
    applies_from: int = None  # from the server's answer
    rejected: bool = False
    arrived: bool = False


class UpdateLog:
    def __init__(self):
        self._entries = []  # in the order sent

    def sent(self, update):
        self._entries.append(_Entry(update))

    def resent(self, update, first_frame):
        """A plan's update sent to the next session, logged as applying from
        its at_frame (or that session's first frame): its answer is not
        awaited."""
        self._entries.append(_Entry(update, max(update.at_frame, first_frame)))

    def _unanswered(self, is_goal):
        for entry in self._entries:
            if (entry.update.is_goal == is_goal and
                    entry.applies_from is None and not entry.rejected):
                return entry
        return None

    def style_applied(self, from_frame):
        """KIND_STYLE_UPDATED: the oldest unanswered style update."""
        entry = self._unanswered(False)
        if entry:
            entry.applies_from = from_frame

    def goal_accepted(self, from_frame):
        entry = self._unanswered(True)
        if entry:
            entry.applies_from = from_frame

    def goal_rejected(self):
        entry = self._unanswered(True)
        if entry:
            entry.rejected = True

    def _in_effect(self, is_goal, frame):
        """Index of the latest update of its kind applied before `frame`."""
        latest = -1
        for i, entry in enumerate(self._entries):
            if (entry.update.is_goal != is_goal or entry.rejected or
                    entry.applies_from is None or entry.applies_from >= frame):
                continue
            if latest < 0 or entry.applies_from >= \
                    self._entries[latest].applies_from:
                latest = i
        return latest

    def frame_received(self, frame, arrived):
        """A frame came (arrived: Frame.goal_arrived); drops what the updates
        in effect superseded."""
        if arrived:
            goal = self._in_effect(True, frame + 1)
            if goal >= 0:
                self._entries[goal].arrived = True
        if len(self._entries) <= PRUNE_ABOVE:
            return
        current = {False: self._in_effect(False, frame + 1),
                   True: self._in_effect(True, frame + 1)}
        kept = []
        for i, entry in enumerate(self._entries):
            c = current[entry.update.is_goal]
            superseded = entry.rejected or (
                0 <= c and i < c and entry.applies_from is not None and
                entry.applies_from <= self._entries[c].applies_from)
            if not superseded:
                kept.append(entry)
        self._entries = kept

    def plan_resume(self, next_frame, fps):
        """The updates to send a session whose first frame is next_frame, in
        order; clears the log (they are logged again as they are sent)."""
        plan = []
        style = self._in_effect(False, next_frame)
        if style >= 0:
            entry = self._entries[style]
            end = entry.applies_from + entry.update.transition_seconds * fps
            if end > next_frame:  # what is left of a transition
                plan.append(dataclasses.replace(
                    entry.update, at_frame=0,
                    transition_seconds=(end - next_frame) / fps))
        goal = self._in_effect(True, next_frame)
        if goal >= 0:
            plan.extend(self._goal_again(self._entries[goal]))
        for entry in self._entries:
            if entry.rejected:
                continue
            if entry.applies_from is not None:
                if entry.applies_from >= next_frame:
                    plan.append(dataclasses.replace(
                        entry.update, at_frame=entry.applies_from))
            else:
                at = entry.update.at_frame
                plan.append(dataclasses.replace(
                    entry.update, at_frame=at if at >= next_frame else 0))
        self._entries = []
        return plan

    @staticmethod
    def _goal_again(entry):
        goal = entry.update.goal
        target = goal.WhichOneof("target")
        if target == "walk_to":
            if not entry.arrived:
                return [dataclasses.replace(entry.update, at_frame=0)]
            if goal.stop_on_arrival:  # it stands at the point
                return [Update(goal=pb.LocomotionGoal(stop=True))]
            return []  # it walks on, as a new session does
        if target in ("walk_along", "stop"):
            return [dataclasses.replace(entry.update, at_frame=0)]
        return []  # walk_on, start: a new session walks, heading held
