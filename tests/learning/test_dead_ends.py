"""``learning.dead_ends``: the two dead ends a hand finds by its own senses, against hand-made
sequences of tries (the worlds' side is in tests/haptics/worlds/test_dead_ends.py)."""

import numpy as np

from haptics.interface import SHAPE_ACTIONS
from haptics.rules import actions as act
from learning.dead_ends import SLOTS, DeadEnds

NAMES = act.ARTICULATED.names


def test_the_shape_actions_are_the_hands_bends():
    assert {NAMES[a] for a in (act.BEND_FINGER, act.UNBEND_FINGER, act.BEND_PALM, act.UNBEND_PALM)} == SHAPE_ACTIONS


def test_a_trap_is_every_action_tried_at_every_configuration_the_joints_reach():
    ends = DeadEnds(NAMES, 1, 4)
    on, off = np.ones(1, bool), np.zeros(1, bool)
    straight, bent = np.array([[1.0, 0, 0, 0]]), np.array([[0, 1.0, 0, 0]])
    palm = (act.BEND_PALM, act.UNBEND_PALM)
    ends.record(np.array([act.BEND_PALM]), on, bent, on)  # where it was put down is not felt
    ends.record(np.array([act.UNBEND_PALM]), on, straight, on)
    assert ends.count[0] == 2 and not ends.trapped()[0]
    for swing, felt in ((act.BEND_PALM, bent), (act.UNBEND_PALM, straight)):
        for a in set(range(len(NAMES))) - set(palm):  # every slide, turn and finger move refused
            ends.record(np.array([a]), off, felt, on)
            assert not ends.stuck()[0]
        ends.record(np.array([swing]), on, felt, on)
    ends.record(np.array([act.UNBEND_PALM]), off, straight, on)  # straight: unbending refused
    assert not ends.trapped()[0]  # bent, bending has not been tried
    ends.record(np.array([act.BEND_PALM]), on, bent, on)
    ends.record(np.array([act.BEND_PALM]), off, bent, on)
    assert ends.trapped()[0] and ends.stuck()[0] and not ends.nothing_allowed()[0]
    ends.record(np.array([act.FORWARD]), on, np.array([[0, 0, 1.0, 0]]), on)  # a slide: a fresh start
    assert not ends.trapped()[0] and ends.count[0] == 1
    ends.placed(on)
    assert ends.count[0] == 0 and ends.at[0] == -1 and not ends.stuck()[0]


def test_joints_that_reach_more_configurations_than_a_trap_holds_are_going_somewhere():
    ends = DeadEnds(NAMES, 1, SLOTS + 2)
    on = np.ones(1, bool)
    felt = np.eye(SLOTS + 2)[:, None]
    ends.record(np.array([act.FORWARD]), on, felt[0], on)
    for k in range(1, SLOTS):
        ends.record(np.array([act.BEND_FINGER]), on, felt[k], on)
    assert ends.count[0] == SLOTS
    ends.record(np.array([act.BEND_FINGER]), on, felt[SLOTS], on)
    assert ends.count[0] == 1 and ends.at[0] == 0 and (ends.felt[0, 0] == felt[SLOTS][0]).all()
