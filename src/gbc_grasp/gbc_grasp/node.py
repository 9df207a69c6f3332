"""ROS node of the grasp stage: SegmentedObject with a handle on `gbc/handled` -> the ranked
grasps on `gbc/grasps` (GraspList) and the best of them on `gbc/grasp` (Grasp), or a
failure with its reason on both; contact + friction-cone markers on `gbc/grasp/markers`.

With `validation.enabled` the planned hand grasps are simulated on the object's mesh
(gbc_physics) for `validation.budget` s of trials and published re-ranked by held share
(grasp_quality); with hand "none" every input is answered INVALID_PARAMETER."""

from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from visualization_msgs.msg import MarkerArray

from gbc_common.colours import HAND_COLOUR
from gbc_common.deadline import Deadline
from gbc_common.errors import GbcError
from gbc_common.model import Grasp, SegmentedObject, Status
from gbc_grasp.hand_planner import hidden_side_note, plan_grasps
from gbc_grasp.params import GraspParams, check_hand
from gbc_grasp.planner import fallback_note
from gbc_grasp.validation import require_hand, validate_ranked
from gbc_grasp.wrench import friction_cone_edges
from gbc_hands.posed import grasp_and_pre_grasp
from gbc_interfaces.msg import Grasp as GraspMsg
from gbc_interfaces.msg import GraspList as GraspListMsg
from gbc_interfaces.msg import SegmentedObject as SegmentedObjectMsg
from gbc_physics.params import SimulationParams, ValidationParams
from gbc_ros import convert, markers
from gbc_ros.stage_node import PIPELINE_QOS, DeclaredParams, StageNode, spin_node

HAND_PARAMETER = "grasp.hand"


def grasp_markers(grasp: Grasp, segmented: SegmentedObject, header) -> list:
    """Contacts and their friction cones, sized to the object."""
    size = 0.15 * max(segmented.mesh.bounding_box_diagonal(), 1e-6)
    cones = [
        friction_cone_edges(c.normal, grasp.friction_coefficient, grasp.cone_edges) for c in grasp.contacts
    ]
    return markers.contact_markers(grasp.contacts, cones, header, size)


def hand_markers(grasp: Grasp, header) -> list:
    """The hand's links at the best grasp (ns "hand") and at its pre-grasp ("pre_grasp")."""
    drawn = []
    for ns, alpha, meshes in zip(("hand", "pre_grasp"), (0.9, 0.3), grasp_and_pre_grasp(grasp), strict=False):
        for index, (vertices, faces) in enumerate(meshes):
            drawn.append(markers.surface_marker(vertices, faces, header, ns, index, alpha, HAND_COLOUR))
    return drawn


def refuse_unloadable_hand(parameters: list) -> SetParametersResult:
    """A set-parameters callback: refuse a `grasp.hand` that does not load, and load a good
    one before it is used (rclpy calls the newest callback first)."""
    for parameter in parameters:
        if parameter.name == HAND_PARAMETER:
            try:
                check_hand(str(parameter.value))
            except GbcError as error:
                return SetParametersResult(successful=False, reason=str(error))
    return SetParametersResult(successful=True)


def best_of(grasps: GraspListMsg) -> GraspMsg:
    """What `gbc/grasp` carries for a GraspList: its first grasp, or its failure."""
    if grasps.grasps:
        best = grasps.grasps[0]
        best.status = grasps.status  # with this stage's timings, set on the list
        return best
    return GraspMsg(
        header=grasps.header, object_id=grasps.object_id, status=grasps.status,
        epsilon=-1.0, grasp_quality=-1.0, handle_part=SegmentedObjectMsg.NO_HANDLE,
    )


class GraspNode(StageNode):
    stage = "grasp"

    def __init__(self) -> None:
        super().__init__("grasp", GraspParams, SegmentedObjectMsg, "gbc/handled", GraspListMsg, "gbc/grasps")
        self.best_publisher = self.create_publisher(GraspMsg, "gbc/grasp", PIPELINE_QOS)
        self._validation = DeclaredParams(self, ValidationParams, prefix="validation.")
        self.marker_publisher = self.create_publisher(MarkerArray, "gbc/grasp/markers", PIPELINE_QOS)
        # rclpy calls the newest callback first: a bad hand is refused before DeclaredParams takes it.
        self.add_on_set_parameters_callback(self._on_set_hand)
        try:
            check_hand(self.params.hand)  # built now, so the first object does not wait for it
        except GbcError as error:
            # Kept: every input is answered INVALID_PARAMETER with this reason until it is fixed.
            self.get_logger().error(f"{HAND_PARAMETER}: {error}")

    def _on_set_hand(self, parameters: list) -> SetParametersResult:
        return refuse_unloadable_hand(parameters)

    def process(self, msg: SegmentedObjectMsg, params: GraspParams, deadline: Deadline) -> GraspListMsg:
        segmented = convert.segmented_from_msg(msg)
        validation = self._validation.value
        if validation.enabled:
            require_hand(params.hand)  # before any work
        grasps = plan_grasps(segmented, params, deadline)
        notes = [fallback_note(segmented, grasps[0]), hidden_side_note(segmented, grasps[0], params)]
        if validation.enabled:
            simulation = SimulationParams(seed=params.seed)
            # A hidden side's contacts lie on the completed mesh.
            checked = validate_ranked(segmented.completed().mesh, grasps, validation.budget, simulation)
            grasps = checked.grasps
            notes.append(checked.note())
        if self.marker_publisher.get_subscription_count():
            self.marker_publisher.publish(
                markers.marker_array(
                    grasp_markers(grasps[0], segmented, msg.header) + hand_markers(grasps[0], msg.header),
                    msg.header,
                )
            )
        if notes[0]:
            self.get_logger().warning(f"{msg.object_id}: {notes[0]}")
        if notes[1]:
            self.get_logger().info(f"{msg.object_id}: {notes[1]}")
        note = "; ".join(n for n in notes if n)
        return convert.grasp_list_to_msg(grasps, msg.header, Status(message=note), object_id=msg.object_id)

    def failure(self, msg: SegmentedObjectMsg, status: Status) -> GraspListMsg:
        return convert.grasp_list_to_msg([], msg.header, status, object_id=msg.object_id)

    def publish_output(self, output: GraspListMsg) -> None:
        """The ranked list on gbc/grasps, then its best grasp (or failure) on gbc/grasp."""
        self.publisher.publish(output)
        self.best_publisher.publish(best_of(output))


def main(args: list[str] | None = None) -> None:
    spin_node(GraspNode, args)
