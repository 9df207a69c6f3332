"""The planning action gbc/plan_grasp, served by the suite's plan_grasp_service process:
feedback per stage, cancel, concurrent goals, every input form, bad goals answered."""

from __future__ import annotations

import pytest

rclpy = pytest.importorskip("rclpy")

from action_msgs.msg import GoalStatus  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

from gbc_common.geometry import sample_surface  # noqa: E402
from gbc_interfaces.action import PlanGrasp  # noqa: E402
from gbc_interfaces.msg import Status as StatusMsg  # noqa: E402
from gbc_objects import make_object  # noqa: E402
from gbc_ros import convert  # noqa: E402
from gbc_ros.pointcloud import arrays_to_cloud  # noqa: E402
from gbc_tools.ros_harness import GoalInFlight as Goal  # noqa: E402
from gbc_tools.ros_harness import spin_until  # noqa: E402

pytestmark = [pytest.mark.ros, pytest.mark.slow]

FRAME = "table"
PIPELINE = ["segmentation", "superquadric", "handle", "grasp"]


@pytest.fixture(scope="module")
def client(suite, test_node) -> ActionClient:
    client = ActionClient(test_node, PlanGrasp, "gbc/plan_grasp")
    assert client.wait_for_server(timeout_sec=60.0)
    # Not destroyed after the module: a status message still in the session node's wait
    # set would then meet a destroyed handle in every later spin. It goes with the node.
    return client


@pytest.fixture(scope="module")
def mug():
    return make_object("mug", seed=8, target_vertices=900).mesh


def mesh_goal(mesh, **fields) -> PlanGrasp.Goal:
    goal = PlanGrasp.Goal(mesh=convert.mesh_to_msg(mesh, Header(frame_id=FRAME)), **fields)
    return goal


def test_feedback_names_each_stage_and_the_result_holds_the_ranked_grasps(client, test_node, mug):
    goal = Goal(client, test_node, mesh_goal(mug, hand_name="franka_hand"))
    result = goal.result()
    assert result.status.success, f"{result.status.code}: {result.status.message}"
    assert goal.answer.status == GoalStatus.STATUS_SUCCEEDED
    # Feedback and result travel apart: the last feedback may reach the client after it.
    spin_until(test_node, lambda: len(goal.feedback) > len(PIPELINE), 10.0)
    assert [f.stage for f in goal.feedback] == [*PIPELINE, "grasp"]
    assert all(b.elapsed >= a.elapsed for a, b in zip(goal.feedback, goal.feedback[1:], strict=False))
    # Without validation the grasp stage is the last: its ranked grasps come as one more
    # feedback, sent before the result (within the goal's time as the result reports it).
    assert not any(f.grasps for f in goal.feedback[:-1])
    found = goal.feedback[-1]
    assert [g.id for g in found.grasps] == [g.id for g in result.grasps]
    assert found.grasps[0].hand_name == "franka_hand"
    action_seconds = {t.stage: t.seconds for t in result.status.timings}["action"]
    assert found.elapsed <= action_seconds
    assert result.grasps and result.grasps[0].hand_name == "franka_hand"
    assert [g.id for g in result.grasps] == [f"{mug.object_id}/{r}" for r in range(len(result.grasps))]
    assert result.grasps[0].grasp_pose.header.frame_id == FRAME
    assert result.segmented_object.handle_part == result.grasps[0].handle_part
    # With validation, the grasps planned so far come as feedback before the trials.
    validated = Goal(client, test_node, mesh_goal(mug, hand_name="franka_hand", validate=True,
                                                  validation_budget=0.3))
    assert validated.result().status.success
    stages = [f.stage for f in validated.feedback]
    assert stages == [*PIPELINE, "validation"]
    assert validated.feedback[-1].grasps and validated.feedback[-1].grasps[0].hand_name == "franka_hand"


def test_cancel_stops_the_hand_search_and_the_server_goes_on(client, test_node, mug):
    # The Allegro finds no grasp on this mug's handle quickly: its search would run on to
    # its 600 wrist poses (seconds) under this budget; the cancel lands inside it.
    goal = Goal(client, test_node, mesh_goal(mug, hand_name="allegro_right", time_budget=60.0))
    assert goal.accepted()
    assert spin_until(test_node, lambda: any(f.stage == "grasp" for f in goal.feedback), 60.0)
    cancelling = goal.handle.cancel_goal_async()
    assert spin_until(test_node, cancelling.done, 30.0)
    assert len(cancelling.result().goals_canceling) == 1
    result = goal.result()
    assert goal.answer.status == GoalStatus.STATUS_CANCELED
    assert result.status.code == StatusMsg.CANCELED and result.status.stage == "grasp"
    assert "cancelled during grasp" in result.status.message and not result.grasps
    served = Goal(client, test_node, mesh_goal(mug, fingers=3))
    assert served.result().status.success


def test_cancel_stops_the_cloud_reconstruction(client, test_node, mug):
    # Reconstructing this cloud takes seconds (normal orientation, then several Poisson
    # solves); the cancel lands inside it and the goal stops there, before segmentation.
    samples = sample_surface(mug, 20000, seed=2).points
    cloud = PlanGrasp.Goal(cloud=arrays_to_cloud(samples, None, Header(frame_id=FRAME)),
                           object_id="cloud_mug", fingers=3, time_budget=60.0)
    goal = Goal(client, test_node, cloud)
    assert goal.accepted()
    assert spin_until(test_node, lambda: any(f.stage == "cloud_to_mesh" for f in goal.feedback), 60.0)
    cancelling = goal.handle.cancel_goal_async()
    assert spin_until(test_node, cancelling.done, 30.0)
    result = goal.result()
    assert goal.answer.status == GoalStatus.STATUS_CANCELED
    assert result.status.code == StatusMsg.CANCELED and result.status.stage == "cloud_to_mesh"
    assert [f.stage for f in goal.feedback] == ["cloud_to_mesh"]
    assert not result.grasps


def test_concurrent_goals_each_get_their_own_result(client, test_node):
    objects = [make_object(name, seed=9, target_vertices=700).mesh for name in ("mug", "hammer", "pan")]
    goals = [Goal(client, test_node, mesh_goal(mesh, fingers=3, seed=index))
             for index, mesh in enumerate(objects)]
    results = [goal.result() for goal in goals]
    for mesh, result in zip(objects, results, strict=True):
        assert result.status.success, result.status.message
        assert result.segmented_object.object_id == mesh.object_id
        assert all(g.object_id == mesh.object_id for g in result.grasps)


def test_cloud_and_shape_mesh_goals_and_bad_goals(client, test_node, mug):
    shape = PlanGrasp.Goal(shape_mesh=convert.mesh_to_shape_msg(mug), shape_header=Header(frame_id=FRAME),
                           object_id="shape_mug", fingers=3)
    result = Goal(client, test_node, shape).result()
    assert result.status.success, result.status.message
    assert result.grasps[0].object_id == "shape_mug" and result.grasps[0].header.frame_id == FRAME
    samples = sample_surface(mug, 6000, seed=1).points
    cloud = PlanGrasp.Goal(cloud=arrays_to_cloud(samples, None, Header(frame_id=FRAME)),
                           object_id="cloud_mug", fingers=3)
    answered = Goal(client, test_node, cloud)
    result = answered.result()
    assert answered.feedback and answered.feedback[0].stage == "cloud_to_mesh"
    assert result.status.code != StatusMsg.INTERNAL_ERROR, result.status.message
    assert result.segmented_object.object_id == "cloud_mug"
    both = mesh_goal(mug, shape_mesh=convert.mesh_to_shape_msg(mug))
    refused = Goal(client, test_node, both)
    result = refused.result()
    assert refused.answer.status == GoalStatus.STATUS_ABORTED
    assert result.status.code == StatusMsg.INVALID_INPUT
    assert "goal holds mesh and shape_mesh: give exactly one input" in result.status.message
    unframed = Goal(client, test_node, PlanGrasp.Goal(mesh=convert.mesh_to_msg(mug, Header())))
    assert unframed.result().status.code == StatusMsg.INVALID_INPUT


def test_a_cancel_is_served_while_more_goals_run_than_threads(client, test_node):
    # Goals that would each search for their whole 60 s (no force closure on a sphere at
    # mu 0.01), more of them than the node's executor threads (4): the cancel of one is
    # answered, and that goal ends, while every other still runs.
    import trimesh

    from gbc_common.model import ObjectMesh

    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.04)
    sphere = ObjectMesh(ball.vertices, ball.faces, object_id="ball")
    goals = [Goal(client, test_node, mesh_goal(sphere, fingers=3, friction_coefficient=0.01,
                                               time_budget=60.0, seed=s)) for s in range(6)]
    assert all(goal.accepted() for goal in goals)
    first = goals[0]
    assert spin_until(test_node, lambda: any(f.stage == "grasp" for f in first.feedback), 120.0)
    cancelling = first.handle.cancel_goal_async()
    assert spin_until(test_node, cancelling.done, 60.0)
    assert first.result().status.code == StatusMsg.CANCELED
    assert not any(goal._result.done() for goal in goals[1:]), "the cancel waited for other goals"
    for goal in goals[1:]:
        goal.handle.cancel_goal_async()
    for goal in goals[1:]:
        assert goal.result().status.code == StatusMsg.CANCELED


def test_ctrl_c_in_gbc_call_action_cancels_the_goal(client, test_node, tmp_path):
    import signal
    import subprocess
    import sys

    import trimesh
    from action_msgs.msg import GoalStatusArray
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    path = tmp_path / "ball.ply"
    trimesh.creation.icosphere(subdivisions=3, radius=0.04).export(path)
    # The action's status topic is transient local: the latest status reaches a late joiner.
    seen_status: list = []
    status_qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                            reliability=ReliabilityPolicy.RELIABLE)
    subscription = test_node.create_subscription(GoalStatusArray, "gbc/plan_grasp/_action/status",
                                                 seen_status.append, status_qos)
    command = [sys.executable, "-m", "gbc_tools.cli", "call", str(path), "--action", "--fingers", "3",
               "--mu", "0.01", "--time-budget", "60"]
    call = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = ""
    while call.poll() is None and "[gbc call] grasp" not in seen:
        seen += call.stderr.readline()
    call.send_signal(signal.SIGINT)
    _, rest = call.communicate(timeout=60)
    assert call.returncode == 130 and "Traceback" not in rest, seen + rest

    def cancelled() -> bool:
        return any(s.status == GoalStatus.STATUS_CANCELED for m in seen_status for s in m.status_list)

    assert spin_until(test_node, cancelled, 30.0), "the server's goal was not cancelled"
    test_node.destroy_subscription(subscription)
