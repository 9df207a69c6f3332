"""Commands write only what the user named: `gbc bag rebase` swaps its bag through a
folder of its own, `gbc train-handle` writes weights only where --out says."""

from __future__ import annotations

from pathlib import Path

import pytest

from gbc_tools.cli import main
from gbc_tools.commands.bag import replace_bag


def _bag(path: Path, content: str) -> Path:
    path.mkdir()
    (path / "metadata.yaml").write_text(content)
    return path


def test_rebase_swaps_the_bag_and_leaves_the_users_folders_alone(tmp_path):
    bag = _bag(tmp_path / "regression", "old")
    users = _bag(tmp_path / ".gbc-rebase", "the user's own")  # the name of a fixed staging folder
    replace_bag(bag, lambda path: _bag(path, "new"))
    assert (bag / "metadata.yaml").read_text() == "new"
    assert (users / "metadata.yaml").read_text() == "the user's own"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".gbc-rebase", "regression"]


def test_a_failed_rebase_write_leaves_the_bag_and_no_staging(tmp_path):
    bag = _bag(tmp_path / "regression", "old")

    def fail(path: Path) -> None:
        _bag(path, "half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        replace_bag(bag, fail)
    assert (bag / "metadata.yaml").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["regression"]


def test_train_handle_without_out_leaves_the_shipped_weights(capsys):
    from gbc_handle.model import SHIPPED_WEIGHTS

    before = SHIPPED_WEIGHTS.read_bytes()
    assert main(["train-handle", "--epochs", "1", "--members", "1"]) == 2
    assert "--out FILE" in capsys.readouterr().err
    assert SHIPPED_WEIGHTS.read_bytes() == before
