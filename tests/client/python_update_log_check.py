"""stylemotion.update_log without a server: the plan a resumed session is sent,
by the rules it shares with the C++ UpdateLog (client/update_log.h). Exits 1
on a failure."""

import sys

import stylemotion
from stylemotion.update_log import Update, UpdateLog

failures = []


def check(name, condition):
    if not condition:
        failures.append(name)


log = UpdateLog()
log.sent(Update(weights={"sadwalk": 1}, at_frame=300))
log.style_applied(300)
log.sent(Update(weights={"march": 1}, transition_seconds=4))
log.style_applied(100)
plan = log.plan_resume(160, 30)
check("a ramp's remainder first", plan[0].at_frame == 0 and
      abs(plan[0].transition_seconds - 2.0) < 1e-9)
check("a timed update still ahead keeps its frame", plan[1].at_frame == 300)
check("the plan clears the log", log.plan_resume(160, 30) == [])

log.sent(Update(goal=stylemotion.walk_to(3, 0, 4, stop_on_arrival=True)))
log.goal_accepted(10)
log.frame_received(50, False)
check("a goal not reached is sent again",
      log.plan_resume(51, 30)[0].goal.HasField("walk_to"))
log.sent(Update(goal=stylemotion.walk_to(3, 0, 4, stop_on_arrival=True)))
log.goal_accepted(10)
log.frame_received(80, True)
check("reached with stop_on_arrival: it stands",
      log.plan_resume(81, 30)[0].goal.stop)
log.sent(Update(goal=stylemotion.stop()))
log.goal_rejected()
check("a rejected goal is not sent again", log.plan_resume(90, 30) == [])
log.resent(Update(weights={"march": 1}, at_frame=500), 100)
check("a resent update applies from its frame",
      log.plan_resume(200, 30)[0].at_frame == 500)

if failures:
    print("FAIL: " + "; ".join(failures))
    sys.exit(1)
print("update log: all checks passed")
