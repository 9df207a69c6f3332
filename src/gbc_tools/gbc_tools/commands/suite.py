"""`gbc suite`: start every node of GBC as its own process (Ctrl-C stops them)."""

from __future__ import annotations

import argparse


def register(subparsers) -> argparse.ArgumentParser:
    from gbc_tools import suite

    parser = subparsers.add_parser("suite", help="run the node suite and the full-grasp service")
    suite.build_parser(parser)
    parser.set_defaults(func=suite.run_suite)
    return parser
