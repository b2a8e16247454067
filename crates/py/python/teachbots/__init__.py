"""teachbots from Python: small robots that learn by integer Q-learning, and their teachers.

The simulator, the robots' brain and the lab of teachbots (a Rust workspace), opened to
Python without giving up their speed: the step loops run in Rust, readings come back as numpy
arrays (one array for all robots, and for all worlds of a batch), errors come back as
exceptions with the messages of the ``teachbots`` command line.

* :class:`World` — one world (``"open"``, ``"follow-training"``, ``"multi-target"``, ``"stand-in"`` or a TOML
  file): ``step()``, poses, raw sensors, outputs, captures, advice, wheels, placement, tables.
* :class:`VecWorld` — ``n`` worlds stepped together across threads, read as batches.
* :mod:`teachbots.envs` — ``Follow`` (Gymnasium) and ``MultiTarget`` (PettingZoo).
* :class:`Lesson` — the lab's teaching session with a Python callable (or one of the lab's
  teachers) holding the remote; :func:`teach` — E3's own teaching function.
* :class:`CompactQ` — the brain's compact Q-learning as a baseline agent.
* :mod:`teachbots.sweep` — ``reproduce`` sharded over Ray tasks, merged into one report.
* ``python -m teachbots.bench`` — the speed of all this beside IR-SIM.
"""

from ._core import (
    FOLLOW_PERCEPT,
    LOST_REWARD,
    MULTI_PERCEPT,
    NO_TARGET,
    Q_MAX,
    VERSION,
    CompactQ,
    InternalError,
    LabError,
    Lesson,
    ScenarioError,
    SimError,
    TableError,
    TeachbotsError,
    VecWorld,
    World,
    expert_action,
    load_tables,
    merge,
    reproduce,
    save_tables,
    state_from_lights,
    state_label,
    state_weight_reward,
    teach,
)

__version__ = VERSION

#: The follow actions, in table column order (an action is its index).
ACTIONS = ("right", "left", "forward", "stop")

#: The built-in scenarios.
SCENARIOS = ("open", "follow-training", "multi-target", "stand-in")


class Lights:
    """The bits of a chaser's light system (``World.outputs()["lights"]``, a teacher's view)."""

    TARGET = 1
    LEFT = 2
    RIGHT = 4
    CLOSE = 8
    FAR = 16
    CAPTURE = 32


__all__ = [
    "ACTIONS",
    "SCENARIOS",
    "Lights",
    "World",
    "VecWorld",
    "Lesson",
    "CompactQ",
    "teach",
    "reproduce",
    "merge",
    "load_tables",
    "save_tables",
    "state_from_lights",
    "expert_action",
    "state_label",
    "state_weight_reward",
    "TeachbotsError",
    "ScenarioError",
    "SimError",
    "TableError",
    "LabError",
    "InternalError",
    "Q_MAX",
    "LOST_REWARD",
    "NO_TARGET",
    "FOLLOW_PERCEPT",
    "MULTI_PERCEPT",
]
