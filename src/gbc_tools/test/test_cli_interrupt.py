"""Ctrl-C during a command (after imports and parsing): `gbc` returns 130."""

from __future__ import annotations

from pathlib import Path

from gbc_tools import cli
from gbc_tools.commands import segment

MUG = Path(__file__).resolve().parents[1] / "gbc_tools" / "examples" / "mug.ply"


def test_interrupt_inside_the_command_returns_130(monkeypatch):
    reached = []

    def interrupted(args) -> int:
        reached.append(args.mesh)
        raise KeyboardInterrupt

    monkeypatch.setattr(segment, "run", interrupted)  # registered as the parser's func
    assert cli.main(["segment", str(MUG)]) == cli.INTERRUPTED == 130
    assert reached == [str(MUG)], "the command itself was interrupted, not the parsing"
