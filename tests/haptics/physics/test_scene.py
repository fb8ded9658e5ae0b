"""The hand-viewing scene stays in step with the scenes the runs build."""

import mujoco
import numpy as np
import pytest

from haptics.objects import parse_object
from haptics.physics import PhysicalHands
from haptics.physics.scene import ASSETS, SceneConfig, build_model
from haptics.rules import ArticulatedRules

pytestmark = pytest.mark.mujoco


def test_scene_xml_compiles_with_the_run_options():
    xml = mujoco.MjModel.from_xml_path(str(ASSETS / "scene.xml"))
    built = build_model(parse_object("cube"), [], SceneConfig())
    assert xml.opt.timestep == built.opt.timestep
    assert xml.opt.integrator == built.opt.integrator and xml.opt.solver == built.opt.solver
    assert xml.opt.iterations == built.opt.iterations
    np.testing.assert_array_equal(xml.opt.gravity, built.opt.gravity)


def test_scene_xml_start_keyframe_is_the_placed_start():
    xml = mujoco.MjModel.from_xml_path(str(ASSETS / "scene.xml"))
    d = mujoco.MjData(xml)
    mujoco.mj_resetDataKeyframe(xml, d, 0)
    hands = PhysicalHands(parse_object("cube"), [()])
    hands.place([ArticulatedRules(parse_object("cube")).start()])
    pose = hands.poses[0]
    np.testing.assert_allclose(d.mocap_pos[0], pose.pos, atol=1e-9)
    mujoco.mj_step(xml, d, nstep=50)
    assert d.sensor("palm_touch").data[0] > 0.02 and d.sensor("finger_touch").data[0] > 0.02
