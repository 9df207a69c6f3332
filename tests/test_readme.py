"""The docs document every message field and parameter: their tables are generated and
current; the README's links lead somewhere."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def load_msg_table():
    spec = importlib.util.spec_from_file_location("msg_table", ROOT / "scripts" / "msg_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_interface_tables_are_current():
    msg_table = load_msg_table()
    document = (ROOT / "docs" / "interfaces.md").read_text()
    assert msg_table.render() in document, "run: python scripts/msg_table.py --write"


def test_every_message_and_field_is_documented_with_a_meaning():
    msg_table = load_msg_table()
    msg_files = sorted((ROOT / "src" / "gbc_interfaces" / "msg").glob("*.msg"))
    assert {p.stem for p in msg_files} == set(msg_table.ORDER), "add new messages to ORDER"
    interfaces = ROOT / "src" / "gbc_interfaces"
    for path in msg_files + sorted(interfaces.glob("srv/*.srv")) + sorted(interfaces.glob("action/*.action")):
        for kind, name, comment in msg_table.rows(path.read_text().replace("---", "")):
            assert comment, f"{path.name}: field {name} ({kind}) has no comment"


def test_readme_parameter_tables_are_current():
    spec = importlib.util.spec_from_file_location("param_table", ROOT / "scripts" / "param_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    document = (ROOT / "docs" / "parameters.md").read_text()
    assert module.render() in document, "run: python scripts/param_table.py --write"


def test_parameter_yaml_names_real_parameters_with_valid_values():
    import dataclasses

    import yaml

    from gbc_tools.pipeline import stage_params_types

    stages = stage_params_types()
    config = yaml.safe_load((ROOT / "src" / "gbc_bringup" / "config" / "gbc.yaml").read_text())
    sections = config["/**"]["ros__parameters"]
    assert set(sections) <= set(stages)
    for namespace, values in sections.items():
        params = stages[namespace]
        assert set(values) <= {f.name for f in dataclasses.fields(params)}, namespace
        params(**values).validate()


def test_every_relative_link_of_the_readme_and_docs_exists():
    import re

    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", page.read_text()):
            assert (page.parent / target).exists(), f"{page.name} links to missing {target}"


def _fill(message, values: dict) -> None:
    """What `ros2 service call` does with its YAML: nested fields set by name."""
    for name, value in values.items():
        if isinstance(value, dict):
            _fill(getattr(message, name), value)
        else:
            setattr(message, name, value)


def test_the_readme_service_call_example_is_a_request_the_pipeline_grasps():
    import re

    import pytest
    import yaml

    pytest.importorskip("rclpy")
    from gbc_interfaces.srv import PlanGrasp
    from gbc_ros import convert
    from gbc_tools.pipeline import PipelineConfig, run_pipeline

    readme = (ROOT / "README.md").read_text()
    command = r'ros2 service call /gbc/plan_grasp gbc_interfaces/srv/PlanGrasp "(.*?)"\n```'
    call = re.search(command, readme, re.S)
    assert call, "the README's ros2 service call example is gone"
    request = PlanGrasp.Request()
    _fill(request, yaml.safe_load(call.group(1)))
    config = PipelineConfig()
    config.grasp = config.grasp.__class__(hand=request.hand_name)
    result = run_pipeline(convert.mesh_from_msg(request.mesh), config)
    assert result.status.success, result.status.message
    assert result.grasps[0].hand_name == "franka_hand" and request.mesh.header.frame_id == "world"


def test_the_readme_action_example_is_the_service_example_as_a_goal():
    import re

    import pytest
    import yaml

    pytest.importorskip("rclpy")
    from gbc_interfaces.action import PlanGrasp as PlanGraspAction
    from gbc_interfaces.srv import PlanGrasp

    readme = (ROOT / "README.md").read_text()
    examples = {}
    for name, command in (("service", r"ros2 service call /gbc/plan_grasp gbc_interfaces/srv/PlanGrasp"),
                          ("action", r"ros2 action send_goal --feedback /gbc/plan_grasp "
                                     r"gbc_interfaces/action/PlanGrasp")):
        found = re.search(command + r' "(.*?)"\n```', readme, re.S)
        assert found, f"the README's {name} example is gone"
        examples[name] = yaml.safe_load(found.group(1))
    goal, request = PlanGraspAction.Goal(), PlanGrasp.Request()
    _fill(goal, examples["action"])  # every field name is one of the goal's
    _fill(request, examples["service"])
    assert goal.hand_name == request.hand_name and goal.mesh == request.mesh  # which the pipeline grasps
    assert len(goal.mesh.vertices) == 24 and len(goal.mesh.triangles) == 36
