import numpy as np
import pytest

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.geometry import face_normals
from gbc_common.model import NO_HANDLE, ObjectMesh, Part, SegmentedObject
from gbc_grasp import GraspParams, fallback_note, plan_grasp, plan_grasp_with_result
from gbc_grasp.closure import ferrari_canny_epsilon, hull_force_closure, lp_force_closure
from gbc_grasp.sampler import part_center_and_length
from gbc_grasp.wrench import primitive_wrenches

# Enough budget that the stopping rule is grasps_to_rank, so results are deterministic.
FAST = GraspParams(time_budget=30.0, grasps_to_rank=3, candidate_count=600)


def _independent_wrenches(segmented, grasp):
    center, length = part_center_and_length(segmented.mesh,
                                            segmented.part_faces(grasp.handle_part))
    points = np.array([c.position for c in grasp.contacts])
    normals = np.array([c.normal for c in grasp.contacts])
    return primitive_wrenches(points, normals, grasp.friction_coefficient, grasp.cone_edges,
                              center, length).reshape(-1, 6)


def _point_on_face(mesh, face, point):
    a, b, c = mesh.vertices[mesh.faces[face]]
    matrix = np.column_stack([b - a, c - a])
    (u, v), *_ = np.linalg.lstsq(matrix, point - a, rcond=None)
    return np.allclose(a + u * (b - a) + v * (c - a), point, atol=1e-9) and min(u, v) >= -1e-9 \
        and u + v <= 1 + 1e-9


@pytest.mark.parametrize(("fingers", "mu"), [(3, 0.5), (4, 0.3), (5, 1.0)])
def test_planned_grasp_is_force_closure_on_the_handle(two_part, fingers, mu):
    params = FAST.replace(fingers=fingers, friction_coefficient=mu)
    grasp = plan_grasp(two_part, params)
    assert len(grasp.contacts) == fingers
    assert [c.finger for c in grasp.contacts] == list(range(fingers))
    assert grasp.handle_part == 1 and grasp.object_id == "two_part"
    normals = face_normals(two_part.mesh)
    for contact in grasp.contacts:
        assert two_part.face_labels[contact.face] == 1  # on the handle part only
        assert _point_on_face(two_part.mesh, contact.face, contact.position)
        np.testing.assert_allclose(contact.normal, normals[contact.face], atol=1e-12)  # outward
    positions = np.array([c.position for c in grasp.contacts])
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=-1)[~np.eye(fingers, dtype=bool)]
    assert gaps.min() >= params.min_contact_distance
    wrenches = _independent_wrenches(two_part, grasp)
    assert grasp.force_closure
    assert hull_force_closure(wrenches) and lp_force_closure(wrenches)
    epsilon = ferrari_canny_epsilon(wrenches)  # of the returned contacts, recomputed
    assert epsilon > 0
    assert grasp.epsilon == pytest.approx(epsilon, rel=1e-9)
    assert grasp.grasp_quality == pytest.approx(epsilon, rel=1e-9)  # point contacts: quality is epsilon
    assert 0 < grasp.basis_quality <= 1
    assert grasp.friction_coefficient == mu and grasp.cone_edges == 8


def test_best_is_at_least_the_first_and_counts_add_up(two_part):
    grasp, result = plan_grasp_with_result(two_part, FAST.replace(grasps_to_rank=6))
    assert result.first is not None and result.best is not None
    assert len(result.grasps) == 6
    assert result.best.epsilon == max(g.epsilon for g in result.grasps)
    assert result.best.epsilon >= result.first.epsilon
    # The returned contacts are the best grasp's: their epsilon, recomputed, is the best one.
    recomputed = ferrari_canny_epsilon(_independent_wrenches(two_part, grasp))
    assert recomputed == pytest.approx(result.best.epsilon, rel=1e-9)
    assert result.verification_failures == 0
    assert result.certified >= len(result.grasps)
    assert result.placements_accepted <= result.placements_tried
    assert result.nth_finger_tests > 0
    assert result.time_to_first_certified <= result.time_to_first <= result.elapsed


def test_same_seed_same_grasp_other_seed_other_grasp(two_part):
    first = plan_grasp(two_part, FAST)
    again = plan_grasp(two_part, FAST)
    other = plan_grasp(two_part, FAST.replace(seed=7))
    positions = [np.array([c.position for c in g.contacts]) for g in (first, again, other)]
    np.testing.assert_array_equal(positions[0], positions[1])
    assert first.epsilon == again.epsilon
    assert not np.array_equal(positions[0], positions[2])


def test_units_do_not_change_the_grasp_quality(two_part):
    scaled = SegmentedObject(
        mesh=type(two_part.mesh)(two_part.mesh.vertices * 1000, two_part.mesh.faces),
        face_labels=two_part.face_labels, parts=two_part.parts, handle_part=1,
    )
    metres = plan_grasp(two_part, FAST)
    millimetres = plan_grasp(scaled, FAST.replace(min_contact_distance=5.0))
    assert millimetres.epsilon == pytest.approx(metres.epsilon, rel=1e-6)


@pytest.mark.parametrize(
    ("change", "code"),
    [
        ({"fingers": 2}, ErrorCode.INVALID_PARAMETER),
        ({"fingers": 11}, ErrorCode.INVALID_PARAMETER),
        ({"friction_coefficient": 0.0}, ErrorCode.INVALID_PARAMETER),
        ({"friction_coefficient": -0.5}, ErrorCode.INVALID_PARAMETER),
        ({"friction_coefficient": 50.0}, ErrorCode.INVALID_PARAMETER),
        ({"friction_coefficient": float("nan")}, ErrorCode.INVALID_PARAMETER),
        ({"cone_edges": 2}, ErrorCode.INVALID_PARAMETER),
    ],
)
def test_bad_parameters_fail_clearly(change, code):
    with pytest.raises(GbcError) as error:
        GraspParams().replace(**change)
    assert error.value.code == code
    assert next(iter(change)) in str(error.value)


def test_unvalidated_bad_parameters_are_caught_by_plan_grasp(two_part):
    import dataclasses

    bad = dataclasses.replace(GraspParams(), fingers=2)  # dataclasses.replace skips validate
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, bad)
    assert error.value.code == ErrorCode.INVALID_PARAMETER


def test_no_handle_and_empty_part(two_part):
    two_part.handle_part = NO_HANDLE
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, FAST)
    assert error.value.code == ErrorCode.NO_HANDLE
    two_part.handle_part = 5  # a label no face carries
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, FAST)
    assert error.value.code == ErrorCode.INVALID_INPUT
    assert "no faces" in str(error.value)


def test_flat_handle_is_degenerate(flat):
    with pytest.raises(GbcError) as error:
        plan_grasp(flat, FAST)
    assert error.value.code == ErrorCode.DEGENERATE_GEOMETRY
    assert "flat" in str(error.value)


def test_handle_smaller_than_the_fingers_is_degenerate(two_part):
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, FAST.replace(min_contact_distance=0.5))
    assert error.value.code == ErrorCode.DEGENERATE_GEOMETRY
    assert "too small" in str(error.value)


def test_no_force_closure_within_the_budget(two_part):
    # No basis reaches Q = 1 (orthogonal wrenches of equal length), so nothing is tried.
    with pytest.raises(GbcError) as error:
        plan_grasp(two_part, FAST.replace(threshold=1.0, time_budget=0.05))
    assert error.value.code == ErrorCode.NO_FORCE_CLOSURE
    assert "0.05 s" in str(error.value)


@pytest.mark.parametrize("test", ["hull", "lp"])
def test_random_baseline_finds_exactly_verified_grasps(two_part, test):
    from gbc_grasp.baseline import random_search
    from gbc_grasp.sampler import sample_candidates

    candidates = sample_candidates(two_part.mesh, two_part.part_faces(1), 400, 0.5, 8, 0)
    result = random_search(candidates, 4, test, time_budget=30.0, seed=0,
                           min_contact_distance=0.005, grasps_to_rank=3)
    assert len(result.grasps) == 3
    for grasp in result.grasps:
        wrenches = candidates.wrenches[grasp.indices].reshape(-1, 6)
        assert hull_force_closure(wrenches) and lp_force_closure(wrenches)
        assert grasp.epsilon == pytest.approx(ferrari_canny_epsilon(wrenches))
    assert result.best.epsilon == max(g.epsilon for g in result.grasps)


def test_result_does_not_depend_on_the_budget_when_the_counts_stop_the_search(two_part):
    # Counts (grasps_to_rank, grasps_to_refine) end every phase long before either budget.
    short = plan_grasp(two_part, FAST.replace(time_budget=10.0))
    long = plan_grasp(two_part, FAST.replace(time_budget=60.0))
    assert [c.face for c in short.contacts] == [c.face for c in long.contacts]
    np.testing.assert_array_equal([c.position for c in short.contacts],
                                  [c.position for c in long.contacts])
    assert short.epsilon == long.epsilon


def test_first_and_best_are_verified_and_ranking_screens_then_refines(two_part):
    from gbc_grasp.planner import search_grasps
    from gbc_grasp.sampler import sample_candidates

    candidates = sample_candidates(two_part.mesh, two_part.part_faces(1), 600, 0.5, 8, 0)
    params = FAST.replace(grasps_to_rank=10, grasps_to_refine=3)
    result = search_grasps(candidates, params)
    assert result.certified == len(result.grasps) == result.screened == 10
    assert result.refined == 3 and result.verification_failures == 0
    for grasp in (result.first, result.best):
        wrenches = candidates.wrenches[grasp.indices].reshape(-1, 6)
        assert grasp.force_closure and lp_force_closure(wrenches) and hull_force_closure(wrenches)
    # Refined = the 3 best by the inscribed cone's epsilon, a lower bound of the true one.
    refined = [g for g in result.grasps if g.epsilon > 0]
    assert len(refined) == 3
    screens = sorted((g.screen_epsilon for g in result.grasps), reverse=True)
    assert sorted(g.screen_epsilon for g in refined) == sorted(screens[:3])
    for grasp in refined:
        assert grasp.screen_epsilon <= grasp.epsilon + 1e-12
    assert result.best.epsilon == max(g.epsilon for g in refined)
    assert result.time_to_first <= result.time_to_first_verified <= result.elapsed
    # rank=False: the first certified grasp ends the search, and it is LP-verified.
    first_only = search_grasps(candidates, params, rank=False)
    assert len(first_only.grasps) == 1 and first_only.best is first_only.first
    assert first_only.first.force_closure
    np.testing.assert_array_equal(first_only.first.indices, result.first.indices)


def _with_flat_handle(base: SegmentedObject, flat: SegmentedObject,
                      scores: tuple[float, float]) -> SegmentedObject:
    """The two-part object plus a flat patch (label 2) chosen as the handle; the body and
    the cylinder carry the given handle scores."""
    patch = flat.mesh
    mesh = ObjectMesh(
        vertices=np.vstack([base.mesh.vertices, patch.vertices + np.array([0.0, 0.0, 0.3])]),
        faces=np.vstack([base.mesh.faces, patch.faces + base.mesh.vertex_count]),
        object_id="flat_handle",
    )
    labels = np.r_[base.face_labels, [2, 2]]
    parts = [*base.parts, Part(label=2, face_count=2)]
    for part, score in zip(parts, (*scores, 0.9), strict=True):
        part.handle_score = score
    return SegmentedObject(mesh=mesh, face_labels=labels, parts=parts, handle_part=2)


@pytest.mark.parametrize(("scores", "expected"), [((0.2, 0.5), 1), ((0.6, 0.3), 0)])
def test_ungraspable_handle_falls_back_to_the_next_part_by_score(two_part, flat, scores, expected):
    segmented = _with_flat_handle(two_part, flat, scores)
    grasp = plan_grasp(segmented, FAST)
    assert grasp.handle_part == expected and grasp.force_closure
    assert set(segmented.face_labels[[c.face for c in grasp.contacts]]) == {expected}
    assert lp_force_closure(_independent_wrenches(segmented, grasp))
    assert fallback_note(segmented, grasp) == (
        f"handle part 2 cannot carry the grasp; grasped part {expected}, the next by handle score"
    )
    with pytest.raises(GbcError) as error:
        plan_grasp(segmented, FAST.replace(fallback_to_next_part=False))
    assert error.value.code == ErrorCode.DEGENERATE_GEOMETRY and "flat" in str(error.value)


def test_with_no_time_left_to_refine_the_best_screened_grasp_is_returned_verified(two_part, monkeypatch):
    """A budget that fits no full-cone epsilon (simulated: its cost taken as unbounded)
    still returns the best screened grasp, LP-verified, with the half-edge cone's epsilon."""
    from gbc_grasp import planner

    monkeypatch.setattr(planner, "REFINE_OVER_SCREEN", float("inf"))
    grasp, result = plan_grasp_with_result(two_part, GraspParams(seed=3, time_budget=5.0))
    assert result.refined == 0 and result.screened >= 1
    best = max(result.grasps[: result.screened], key=lambda g: g.screen_epsilon)
    assert result.best is best and grasp.epsilon == best.screen_epsilon > 0
    assert grasp.force_closure and lp_force_closure(_independent_wrenches(two_part, grasp))
    assert grasp.epsilon <= ferrari_canny_epsilon(_independent_wrenches(two_part, grasp)) + 1e-12
