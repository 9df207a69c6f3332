"""The README documents every message field: its interface tables are generated and current."""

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
    readme = (ROOT / "README.md").read_text()
    assert msg_table.render() in readme, "run: python scripts/msg_table.py --write"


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
    assert module.render() in (ROOT / "README.md").read_text(), "run: python scripts/param_table.py --write"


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
