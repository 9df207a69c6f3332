"""`gbc simulate MESH --hand NAME`: plan hand grasps, then simulate each in MuJoCo.

The whole pipeline with that hand, then every grasp of the ranked list (within `--budget`
seconds of trials, default all) through gbc_physics' protocol: approach, close, squeeze;
lift and shake; six gravity directions. JSON: success, message, code, object_id,
hand_name, simulated / offered / held counts, decomposition_time and trial_time (s),
params (the SimulationParams used, and the budget), timings, and `grasps` re-ranked by
held share, each with rank, id, planner_rank, planner_id, planner_quality (epsilon),
held, held_share, displacement (m), rotation (deg), fingers_after_squeeze, tests (name,
held, displacement, rotation, fingers_in_contact), wall_time and simulated_time (s).
Physics lengths are metres whatever `--units`. `--png` / `--gif` draw key frames of the
best grasp's trial (matplotlib: MuJoCo's renderer needs OpenGL).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from gbc_tools.commands.common import add_mesh_options, emit, exit_code, load_input_mesh

EVERY_GRASP = 3600.0  # s: the largest validation budget, "simulate them all"
RECORD_EVERY = 10  # steps between recorded frames when a picture is asked for


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    from gbc_physics.params import SimulationParams

    defaults = SimulationParams()
    parser = subparsers.add_parser(
        "simulate",
        help="plan hand grasps and simulate each in MuJoCo: does it hold when lifted, shaken, turned?",
        description="Run the pipeline with a hand, then simulate every grasp of the ranked list "
        "(close, squeeze, lift and shake, six gravity directions) and re-rank them by the share "
        "of the seven tests they held.",
    )
    add_mesh_options(parser, png=False)
    parser.add_argument("--hand", required=True, metavar="NAME",
                        help="a hand of `gbc hands` or a hand.yaml path (not 'none')")
    parser.add_argument("--budget", type=float, default=None,
                        help="seconds of trials; grasps past it are not simulated (default: all)")
    parser.add_argument("--friction", type=float, default=defaults.friction,
                        help="Coulomb friction of the simulation and the planner's mu "
                        f"(default {defaults.friction})")
    parser.add_argument("--density", type=float, default=defaults.density,
                        help=f"object density, kg/m^3 (default {defaults.density:g})")
    parser.add_argument("--time-budget", type=float, default=None, help="seconds for the grasp search")
    parser.add_argument("--hand-grasps", type=int, default=None, help="hand grasps planned, ranked")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice (and the shake)")
    parser.add_argument("--png", metavar="OUT", type=Path, help="write a strip of frames of the best trial")
    parser.add_argument("--gif", metavar="OUT", type=Path, help="write those frames as an animated GIF")
    parser.set_defaults(func=run)
    return parser


def _test(outcome: Any) -> dict[str, Any]:
    return {"name": outcome.name, "held": outcome.held, "displacement": outcome.displacement,
            "rotation": outcome.rotation, "fingers_in_contact": outcome.fingers_in_contact}


def simulation_payload(result: Any, params: Any, budget: float) -> dict[str, Any]:
    """The JSON of a validated pipeline result (see this module's doc)."""
    status, segmented, checked = result.status, result.segmented, result.validation
    payload: dict[str, Any] = {
        "success": status.success,
        "message": status.message or "ok",
        "code": status.code.name,
        "stage": status.stage,
        "object_id": segmented.object_id if segmented is not None else "",
        "hand_name": result.grasp.hand_name if result.grasp is not None else "",
        "simulated": 0, "offered": 0, "held": 0,
        "decomposition_time": 0.0, "trial_time": 0.0,
        "params": {**dataclasses.asdict(params), "budget": budget},
        "units": "m",
        "grasps": [],
        "timings": dict(status.timings),
    }
    if checked is None:
        return payload
    validation = checked.validation
    payload.update(simulated=validation.simulated, offered=validation.offered, held=checked.held,
                   decomposition_time=validation.decomposition_time, trial_time=validation.trial_time)
    for rank, (grasp, trial, planner_rank) in enumerate(
            zip(checked.grasps, validation.trials, checked.planner_ranks, strict=True)):
        planned = checked.planned[planner_rank]
        payload["grasps"].append({
            "rank": rank, "id": grasp.id, "planner_rank": planner_rank, "planner_id": planned.id,
            "planner_quality": planned.grasp_quality, "held": trial.held, "held_share": trial.held_share,
            "displacement": trial.displacement, "rotation": trial.rotation,
            "fingers_after_squeeze": trial.fingers_after_squeeze,
            "tests": [_test(t) for t in trial.tests],
            "wall_time": trial.wall_time, "simulated_time": trial.simulated_time,
        })
    return payload


def simulation_summary(payload: dict[str, Any]) -> str:
    lines = [
        f"{payload['object_id'] or 'object'}: {payload['hand_name'] or 'hand'}, simulated "
        f"{payload['simulated']} of {payload['offered']} grasps, {payload['held']} held "
        f"(decomposition {payload['decomposition_time']:.2f} s, trials {payload['trial_time']:.2f} s)"
    ]
    for row in payload["grasps"]:
        failed = [t["name"] for t in row["tests"] if not t["held"]]
        lines.append(
            f"  #{row['rank']} {row['id']} (planner #{row['planner_rank']}): "
            f"{'HELD' if row['held'] else 'dropped'}, share {row['held_share']:.2f}, moved "
            f"{row['displacement'] * 1e3:.1f} mm, turned {row['rotation']:.1f} deg, "
            f"{row['fingers_after_squeeze']} fingers after squeeze, {row['wall_time']:.2f} s"
            + (f"; failed {', '.join(failed)}" if failed else "")
        )
    if not payload["success"]:
        lines.append(f"FAILED [{payload['code']}] in {payload['stage'] or 'input'}: {payload['message']}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from gbc_grasp.params import check_hand
    from gbc_grasp.validation import require_hand
    from gbc_physics.params import SimulationParams, ValidationParams
    from gbc_tools.pipeline import PipelineConfig, run_pipeline

    require_hand(args.hand)  # bad input: one line and exit 2, before the mesh is read
    check_hand(args.hand, load=False)
    mesh, _ = load_input_mesh(args)
    pictures = args.png is not None or args.gif is not None
    # Bad values raise GbcError(INVALID_PARAMETER): one line and exit 2.
    params = SimulationParams(friction=args.friction, density=args.density,
                              record_every=RECORD_EVERY if pictures else 0)
    budget = EVERY_GRASP if args.budget is None else args.budget
    validation = ValidationParams(enabled=True, budget=budget).validate()
    config = PipelineConfig(seed=args.seed, validation=validation, simulation=params)
    chosen = {"hand": args.hand, "friction_coefficient": args.friction}
    if args.time_budget is not None:
        chosen["time_budget"] = args.time_budget
    if args.hand_grasps is not None:
        chosen["hand_grasps"] = args.hand_grasps
    config.grasp = dataclasses.replace(config.grasp, **chosen)
    result = run_pipeline(mesh, config, until="grasp")
    payload = simulation_payload(result, config.seeded(params), budget)
    if pictures and result.validation is not None:
        from gbc_hands import load_hand
        from gbc_tools.trial_render import render_trial

        best = result.validation.validation.trials[0]
        grasp = result.grasp
        title = (f"{mesh.object_id}: {grasp.hand_name} {grasp.id}, "
                 f"{'held' if best.held else 'dropped'} ({best.held_share:.2f})")
        segmented = result.segmented
        render_trial(segmented.mesh, load_hand(grasp.hand_name), best, png=args.png, gif=args.gif,
                     face_labels=segmented.face_labels, handle_part=segmented.handle_part, title=title)
        for key in ("png", "gif"):
            if getattr(args, key) is not None:
                payload[key] = str(getattr(args, key))
    summary = simulation_summary(payload)
    if not result.status.success and not args.json:
        print(summary.splitlines()[-1], file=sys.stderr)
        return exit_code(result.status)
    emit(args, payload, summary)
    return exit_code(result.status)
