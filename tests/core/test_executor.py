from dataclasses import dataclass, field

import numpy as np

from base_placement import PickOutcome, Pose2D, pick_with_fallback

OBJ = np.array([0.0, 0.0, 0.8])


@dataclass
class Result:
    ok: bool
    reason: str | None = None

    def __bool__(self):
        return self.ok


@dataclass
class FakeRobot:
    """Navigation fails for goals in ``blocked``; a failed drive leaves the robot at ``stuck_at``."""

    pose: Pose2D
    blocked: set = field(default_factory=set)
    stuck_at: dict = field(default_factory=dict)
    pickup_result: object = True
    log: list = field(default_factory=list)

    def current_pose(self):
        self.log.append(("pose", self.pose))
        return self.pose

    def navigate(self, goal):
        self.log.append(("navigate", goal))
        if goal in self.blocked:
            self.pose = self.stuck_at.get(goal, self.pose)
            return False
        self.pose = goal
        return True

    def pickup(self, position):
        self.log.append(("pickup", tuple(position)))
        return self.pickup_result


E, W, N, S = Pose2D(0.6, 0, np.pi), Pose2D(-0.6, 0, 0), Pose2D(0, 0.6, -np.pi / 2), Pose2D(0, -0.6, np.pi / 2)


def test_success_on_first_candidate_runs_pickup_once():
    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0))
    out = pick_with_fallback([W, N, E, S], OBJ, robot)
    assert isinstance(out, PickOutcome) and out.success and out.failure_reason is None
    assert [a.goal for a in out.attempts] == [E]
    assert [e[0] for e in robot.log] == ["pose", "navigate", "pickup"]


def test_fallback_re_ranks_from_where_the_robot_got_stuck():
    # Robot starts east; E fails and leaves it south of the table. From there S is best,
    # not N (which would be next-best from the start).
    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0), blocked={E}, stuck_at={E: Pose2D(0.3, -2.0, 0.0)})
    out = pick_with_fallback([W, N, E, S], OBJ, robot)
    assert [a.goal for a in out.attempts] == [E, S]
    assert [a.navigated for a in out.attempts] == [False, True]
    assert out.attempts[1].start == Pose2D(0.3, -2.0, 0.0)
    assert out.success
    assert sum(1 for e in robot.log if e[0] == "pickup") == 1


def test_every_navigation_fails_no_repeats_no_pickup():
    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0), blocked={E, W, N, S})
    out = pick_with_fallback([W, N, E, S], OBJ, robot)
    goals = [a.goal for a in out.attempts]
    assert sorted(goals, key=lambda p: (p.x, p.y)) == sorted([W, N, E, S], key=lambda p: (p.x, p.y))
    assert len(set(goals)) == 4
    assert not out.success and out.failure_reason == "navigation_failed"
    assert all(e[0] != "pickup" for e in robot.log)


def test_failed_pickup_is_returned_not_retried():
    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0), pickup_result=Result(False, "dropped"))
    out = pick_with_fallback([W, E], OBJ, robot)
    assert not out.success and out.failure_reason == "dropped"
    assert len(out.attempts) == 1 and out.pickup_result.reason == "dropped"
    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0), pickup_result=False)
    assert pick_with_fallback([W, E], OBJ, robot).failure_reason == "pickup_failed"


def test_empty_candidate_set():
    robot = FakeRobot(Pose2D(0, 0, 0))
    out = pick_with_fallback([], OBJ, robot)
    assert not out.success and out.attempts == () and out.failure_reason == "no_candidates"
    assert robot.log == []


def test_on_attempt_callback_sees_each_attempt():
    seen = []
    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0), blocked={E})
    pick_with_fallback([E, W], OBJ, robot, on_attempt=seen.append)
    assert [a.navigated for a in seen] == [False, True]


@dataclass
class PickyRobot(FakeRobot):
    """Pickups succeed only from goals in ``reachable``; elsewhere they report 'unreachable'."""

    reachable: set = field(default_factory=set)

    def pickup(self, position):
        self.log.append(("pickup", tuple(position)))
        return Result(self.pose in self.reachable, None if self.pose in self.reachable else "unreachable")


def test_paper_algorithm_stops_after_a_failed_pickup():
    robot = PickyRobot(Pose2D(2.0, 0.0, 0.0), reachable={W})
    out = pick_with_fallback([E, W], OBJ, robot)
    assert not out.success and out.failure_reason == "unreachable"
    assert [a.goal for a in out.attempts] == [E]
    assert out.attempts[0].pickup_result.reason == "unreachable"


def test_retry_on_unreachable_moves_on_to_the_next_candidate():
    robot = PickyRobot(Pose2D(2.0, 0.0, 0.0), reachable={W})
    out = pick_with_fallback([E, N, W], OBJ, robot, retry_pickup_reasons=frozenset({"unreachable"}))
    assert out.success and [a.goal for a in out.attempts] == [E, N, W]
    assert [bool(a.pickup_result) for a in out.attempts] == [False, False, True]
    # a reason not in the set still ends the run
    robot = PickyRobot(Pose2D(2.0, 0.0, 0.0), pickup_result=Result(False, "dropped"))
    robot.pickup = lambda position: Result(False, "dropped")
    out = pick_with_fallback([E, W], OBJ, robot, retry_pickup_reasons=frozenset({"unreachable"}))
    assert out.failure_reason == "dropped" and len(out.attempts) == 1


def test_retry_exhausts_candidates_and_reports_the_last_pickup():
    robot = PickyRobot(Pose2D(2.0, 0.0, 0.0), reachable=set())
    out = pick_with_fallback([E, W], OBJ, robot, retry_pickup_reasons=frozenset({"unreachable"}))
    assert not out.success and out.failure_reason == "unreachable" and len(out.attempts) == 2


def test_without_fallback_the_first_failed_navigation_ends_the_run():
    from base_placement.core.executor import pick_with_fallback as pick

    class Flaky:
        def __init__(self):
            self.goals = []

        def current_pose(self):
            return Pose2D(0.0, 0.0, 0.0)

        def navigate(self, goal):
            self.goals.append(goal)
            return len(self.goals) > 1

        def pickup(self, position):
            return True

    cands = [Pose2D(1.0, 0.0, 0.0), Pose2D(2.0, 0.0, 0.0)]
    robot = Flaky()
    out = pick(cands, np.zeros(3), robot, fallback=False)
    assert not out.success and out.failure_reason == "navigation_failed" and len(robot.goals) == 1
    robot = Flaky()
    assert pick(cands, np.zeros(3), robot).success and len(robot.goals) == 2


def test_look_hands_the_pickup_the_remeasured_position_and_ranks_the_rest_by_it():
    from base_placement.core.executor import Sighting

    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0))
    moved = OBJ + np.array([0.03, -0.02, 0.0])
    seen = []

    def look(expected):
        seen.append(tuple(expected))
        return Sighting(moved, None, "re-measured")

    out = pick_with_fallback([E, W], OBJ, robot, look=look)
    assert out.success and seen == [tuple(OBJ)]
    assert ("pickup", tuple(moved)) in robot.log
    assert out.attempts[0].sighting.position is moved


def test_a_look_that_says_no_moves_on_without_a_pickup_whatever_the_retry_set():
    from base_placement.core.executor import Sighting

    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0))
    verdicts = iter([Sighting(None, "object_lost"), Sighting(OBJ + 0.01, "unreachable"), Sighting(OBJ, None)])
    out = pick_with_fallback([E, N, W], OBJ, robot, look=lambda expected: next(verdicts))
    assert out.success and [a.goal for a in out.attempts] == [E, N, W]
    assert [a.pickup_result for a in out.attempts] == [None, None, True]
    assert sum(1 for entry in robot.log if entry[0] == "pickup") == 1
    # every look says no: the run ends with the last look's reason, after every candidate
    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0))
    out = pick_with_fallback([E, W], OBJ, robot, look=lambda expected: Sighting(None, "object_lost"))
    assert not out.success and out.failure_reason == "object_lost" and len(out.attempts) == 2
    assert not any(entry[0] == "pickup" for entry in robot.log)


def test_no_look_after_a_failed_navigation():
    from base_placement.core.executor import Sighting

    robot = FakeRobot(Pose2D(2.0, 0.0, 0.0), blocked={E, W})
    looks = []
    out = pick_with_fallback([E, W], OBJ, robot, look=lambda p: looks.append(p) or Sighting(p))
    assert out.failure_reason == "navigation_failed" and looks == []
