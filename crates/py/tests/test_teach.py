"""Python teachers in the lab's teaching session, and the brain's compact Q-learning."""

import numpy as np
import pytest

import teachbots
from teachbots import CompactQ, Lesson, expert_action, state_from_lights


def scripted(now_ms, lights):
    """The lab's scripted expert, written in Python: the ideal action for the lights seen."""
    s = state_from_lights(lights)
    return None if s is None else expert_action(s)


def same_teaching(a, b):
    a, b = dict(a), dict(b)
    for k in ("teacher", "teach_s"):
        a.pop(k), b.pop(k)
    return a == b


@pytest.mark.parametrize("kind", ["scripted", "simulated_human", "none"])
def test_a_lesson_is_e3s_own_teaching(kind):
    """Lesson with one of the lab's teachers gives exactly what E3's teach() gives."""
    lesson = Lesson(kind, seed=21)
    lesson.run(90.0)
    ours = lesson.result(test_s=20.0)
    lab = teachbots.teach(kind, 90.0, seed=21, test_s=20.0)
    assert ours["teacher"] == kind and lab["teacher"] == kind
    assert same_teaching(ours, lab)
    assert ours["test"] is not None and 0 <= ours["test"]["goal_pct"] <= 100


def test_a_python_callable_teaches_as_the_script_does():
    py = Lesson(scripted, seed=8)
    lab = Lesson("scripted", seed=8)
    py.run(120.0)
    lab.run(120.0)
    assert py.teacher == "scripted"  # the callable's __name__
    assert py.tally == lab.tally
    assert np.array_equal(py.table, lab.table)
    assert py.tally["rewards"] > 0 and py.tally["met_count"] >= 5


def test_a_teacher_object_with_advise_and_what_it_sees():
    class Watcher:
        def __init__(self):
            self.seen = []

        def advise(self, now_ms, lights):
            self.seen.append((now_ms, lights))
            return "forward" if lights & teachbots.Lights.TARGET else None

    w = Watcher()
    lesson = Lesson(w, seed=3)
    lesson.run(2.0)
    assert lesson.teacher == "Watcher"
    times = [t for t, _ in w.seen]
    assert times == sorted(times) and len(times) == 2000 // 32 + 1
    assert any(lights & teachbots.Lights.TARGET for _, lights in w.seen)
    t_ms, button, behaviour, state, action, reward = lesson.step()
    assert behaviour in (0, 1) and (button is None or button == 2)


def test_no_button_in_test_mode():
    calls = []
    lesson = Lesson(lambda now, lights: calls.append(now) or 2, seed=3)
    lesson.learning = False
    lesson.run(1.0)
    assert calls == [] and not lesson.learning


def test_a_teachers_exception_and_bad_answers_reach_python():
    def broken(now_ms, lights):
        if now_ms > 500:
            raise KeyError("the teacher tripped")
        return 2

    lesson = Lesson(broken, seed=1)
    with pytest.raises(KeyError, match="tripped"):
        lesson.run(5.0)
    assert 500 < lesson.time_ms < 700  # stopped at the step it failed in
    with pytest.raises(ValueError, match="not an action"):
        Lesson(lambda n, l: "jump", seed=1).run(1.0)
    with pytest.raises(ValueError, match="action 9"):
        Lesson(lambda n, l: 9, seed=1).run(1.0)
    with pytest.raises(ValueError, match="not one of"):
        Lesson("someone")


def test_compact_q_is_the_brains_update():
    q = CompactQ(seed=5, init_max=0)
    assert q.shape == (9, 4) and not q.table.any()
    # Q(s,a) <- clamp(Q + m*r + f(max Q(s'))), f = 0 up to 20, 1 above, 2 above 40, 4 above 80.
    assert q.learn(4, 2, 2, 4) == 2
    t = q.table
    t[7] = [0, 50, 0, 0]
    q.table = t
    assert q.learn(4, 2, 2, 7) == 2 + 2 + 2
    t[7] = [0, 90, 0, 0]
    q.table = t
    assert q.learn(3, 1, -1, 7) == 0 + 0 - 1 + 4
    assert q.learn(3, 1, -1, 0) == 2  # 3 - 1 + 0
    q5 = CompactQ(seed=5, gain=3, init_max=0)
    assert q5.learn(0, 0, 2, 0) == 6
    full = CompactQ(seed=5, init_max=0)
    t = full.table
    t[0] = [240, 0, 0, 0]
    full.table = t
    assert full.learn(0, 0, 2, 0) == 240  # never past Q_MAX = 240
    teacher = CompactQ(seed=5, rule="teacher", init_max=0)
    t = teacher.table
    t[0] = [239, 100, 5, 0]
    teacher.table = t
    assert teacher.learn(0, 0, 2, 0) == 240
    # v = 239 + 2 + f(239) = 245: the excess 5 is taken off the others (floored at 0).
    assert teacher.table[0].tolist() == [240, 95, 0, 0]
    # Greedy picks the largest, ties to the lowest index; roulette P(a) ~ Q(s,a) + 1.
    assert teacher.act(0, explore=False) == 0
    r = CompactQ(seed=9, init_max=0)
    t = r.table
    t[2] = [0, 9, 0, 0]
    r.table = t
    picks = np.bincount([r.act(2) for _ in range(13000)], minlength=4) / 13000
    assert abs(picks[1] - 10 / 13) < 0.02 and abs(picks[0] - 1 / 13) < 0.02
    with pytest.raises(ValueError, match="state 9"):
        r.act(9)
    with pytest.raises(ValueError, match="9 x 4"):
        CompactQ(states=5, actions=5)
    assert CompactQ(states=16, actions=3).shape == (16, 3)
