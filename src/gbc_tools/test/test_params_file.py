"""The suite's parameter-file check: every value a node would reject at start-up is
reported up front, naming the file, the section and the parameter."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from gbc_tools.params_file import (
    QOS_OVERRIDE,
    UNDECLARED,
    ParamsFileError,
    check_params_file,
    declared_parameters,
    node_declarations,
    node_pattern_matches,
    ros_scalar,
)
from gbc_tools.suite import default_params_file


def problems(tmp_path: Path, text: str) -> str:
    path = tmp_path / "params.yaml"
    path.write_text(textwrap.dedent(text))
    with pytest.raises(ParamsFileError) as caught:
        check_params_file(path)
    message = str(caught.value)
    assert str(path) in message
    return message


def test_the_shipped_parameter_file_passes():
    check_params_file(default_params_file())


def test_out_of_range_value_names_parameter_and_range(tmp_path):
    message = problems(tmp_path, """
        /**:
          ros__parameters:
            grasp:
              fingers: 50
    """)
    assert "grasp.fingers = 50 is outside its range [3, 10]" in message


def test_an_unknown_hand_is_refused_naming_the_known_hands(tmp_path):
    message = problems(tmp_path, """
        /**:
          ros__parameters:
            grasp:
              hand: no_such_hand
    """)
    assert "grasp: unknown hand 'no_such_hand'" in message and "franka_hand" in message


def test_node_specific_sections_are_checked_against_that_node(tmp_path):
    message = problems(tmp_path, """
        grasp:
          ros__parameters:
            grasp.fingers: 2
            segmentation.seed: 1
            node:
              queue_limit: 0
        markers:
          ros__parameters:
            node.queue_limit: 5
    """)
    assert "/grasp (line 4): grasp.fingers = 2 is outside its range [3, 10]" in message
    # The service takes every stage's seed from the request: it declares none.
    assert "unknown parameter 'segmentation.seed' for grasp; only segmentation declares it" in message
    assert "node.queue_limit = 0 is outside its range" in message
    assert "unknown parameter 'node.queue_limit' for markers" in message


def test_types_follow_ros_rules(tmp_path):
    message = problems(tmp_path, """
        /**:
          ros__parameters:
            grasp:
              time_budget: 5
              fingers: "4"
              seed: 1.0
              fallback_to_next_part: 1
            use_sim_time: off
    """)
    assert "grasp.time_budget is a double parameter, got integer 5 (write 5.0)" in message
    assert "grasp.fingers is a integer parameter, got string '4'" in message
    assert "grasp.seed is a integer parameter, got double 1.0" in message
    assert "grasp.fallback_to_next_part is a bool parameter, got integer 1" in message
    assert "use_sim_time" not in message  # `off` is a bool to rcl


def test_unknown_names_and_sections_and_broken_yaml(tmp_path):
    message = problems(tmp_path, """
        /**:
          ros__parameters:
            grasp:
              fingres: 4
        gasp:
          ros__parameters:
            grasp.fingers: 4
    """)
    assert "unknown parameter 'grasp.fingres' for any GBC node; did you mean 'grasp.fingers'?" in message
    assert "/gasp (line 6): names no GBC node" in message
    assert "not valid YAML" in problems(tmp_path, "/**:\n  ros__parameters: {grasp: [1,\n")
    assert "no ros__parameters section" in problems(tmp_path, "grasp:\n  fingers: 4\n")
    assert "has no value" in problems(tmp_path, "/**:\n  ros__parameters:\n    grasp:\n      fingers:\n")
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ParamsFileError, match="cannot read parameter file"):
        check_params_file(missing)


def test_checks_across_fields_run_on_the_section_as_a_whole(tmp_path):
    message = problems(tmp_path, """
        /**:
          ros__parameters:
            grasp:
              friction_coefficient: 0.0
    """)
    assert "grasp.friction_coefficient must be > 0" in message


def test_scalars_are_typed_as_rcl_types_them():
    assert ros_scalar("1e-3", quoted=False) == 0.001
    assert ros_scalar("0x10", quoted=False) == 16 and ros_scalar("010", quoted=False) == 8
    assert ros_scalar("yes", quoted=False) is True and ros_scalar("Off", quoted=False) is False
    assert ros_scalar(".inf", quoted=False) == float("inf")
    assert ros_scalar("5", quoted=True) == "5" and ros_scalar("1.5.2", quoted=False) == "1.5.2"
    assert isinstance(ros_scalar("5", quoted=False), int)
    assert isinstance(ros_scalar("5.", quoted=False), float)


def test_node_name_patterns_match_as_in_rcl():
    assert node_pattern_matches("/**", "/grasp") and node_pattern_matches("/**", "/ns/grasp")
    assert node_pattern_matches("/*", "/grasp") and not node_pattern_matches("/*", "/ns/grasp")
    assert node_pattern_matches("grasp", "/grasp") and node_pattern_matches("/**/grasp", "/grasp")
    assert not node_pattern_matches("grasp", "/grasp_x") and not node_pattern_matches("/ns/grasp", "/grasp")


def test_declarations_match_what_the_nodes_declare(monkeypatch):
    """The table the check uses against the real nodes: each node built in-process, its
    declared parameters (names and types) listed."""
    rclpy = pytest.importorskip("rclpy")
    import importlib

    from rclpy.parameter import Parameter

    from gbc_tools.node_table import NODES

    factories = {}

    def capture(name: str):
        def spin_node(factory, *args, **kwargs) -> None:
            factories[name] = factory

        return spin_node

    for name, node in NODES.items():
        module_name, function = node.entry.split(":")
        module = importlib.import_module(module_name)
        monkeypatch.setattr(module, "spin_node", capture(name))
        getattr(module, function)([name])  # the node's main hands its class to spin_node
    assert set(factories) == set(NODES)
    context = rclpy.Context()
    rclpy.init(context=context)
    monkeypatch.setattr(rclpy.node, "get_default_context", lambda: context)
    kinds = {bool: Parameter.Type.BOOL, int: Parameter.Type.INTEGER, float: Parameter.Type.DOUBLE,
             str: Parameter.Type.STRING}
    try:
        tables = node_declarations()
        for name, factory in factories.items():
            node = factory()
            try:
                actual = {p: node.get_parameter(p).type_ for p in node._parameters}
                inputs = [s.topic_name for s in getattr(node, "input_subscriptions", [])]
            finally:
                node.destroy_node()
            # A stage node's inputs take rclpy's QoS overrides (the check accepts them by pattern).
            overrides = {p for p in actual if QOS_OVERRIDE.fullmatch(p)}
            if inputs:
                assert overrides == {f"qos_overrides.{topic}.subscription.{policy}" for topic in inputs
                                     for policy in ("depth", "history", "reliability")}, name
            actual = {p: kind for p, kind in actual.items() if p not in overrides}
            declared = declared_parameters(tables[name], UNDECLARED.get(name, frozenset()))
            expected = {p: kinds[type(d.default)] for p, d in declared.items()}
            assert actual == expected, name
    finally:
        rclpy.try_shutdown(context=context)


def test_input_qos_overrides_are_accepted_and_their_values_checked(tmp_path):
    good = tmp_path / "sensor.yaml"
    good.write_text(textwrap.dedent("""
        /**:
          ros__parameters:
            qos_overrides:
              /gbc/cloud:
                subscription:
                  reliability: best_effort
                  history: keep_last
                  depth: 10
    """))
    check_params_file(good)
    message = problems(tmp_path, """
        /**:
          ros__parameters:
            qos_overrides:
              /gbc/cloud:
                subscription:
                  reliability: sometimes
    """)
    assert "qos_overrides./gbc/cloud.subscription.reliability must be one of reliable" in message


def test_declarations_are_per_node_and_cover_every_namespace():
    """The check's table has one entry per node of the node table, and each documented
    parameter namespace belongs to some node (a namespace no node declares could never be set)."""
    from gbc_tools.node_table import NODES
    from gbc_tools.params_file import parameter_types

    tables = node_declarations()
    assert set(tables) == set(NODES)
    declared = {prefix for prefixes in tables.values() for prefix in prefixes}
    assert declared == set(parameter_types())
