"""The world floor of the project: objects (``haptics.objects``), the hands' rules
(``haptics.rules``), the physical hand in MuJoCo (``haptics.physics``), the worlds a learner
explores (``haptics.worlds``) and rerun recordings of runs (``haptics.recording``).

Nothing here imports the learner or the studies. The learner reaches a world only through
``haptics.interface``, whose names this package exports; importing it loads nothing else.
"""

from haptics.interface import Automaton, NoActionAllowed, Percept, Snapshots, Start, Surface, World

__all__ = ["Automaton", "NoActionAllowed", "Percept", "Snapshots", "Start", "Surface", "World"]
