"""``base-placement bench``: planner speed against the reference and one pass over the cloud."""

from __future__ import annotations

import typer

from base_placement.cli.options import JSON_OPTION, ROBOT_OPTION
from base_placement.cli.output import EXIT_FAILED, err, fail, out, print_json


#: The most timed runs of each kind (the reference takes about a second a run): a bound on the work.
MAX_REPEATS = 1000


def bench_command(
    repeats: int = typer.Option(21, min=1, max=MAX_REPEATS, help="Timed runs of the planner and the one-pass step."),
    reference_repeats: int = typer.Option(5, min=1, max=MAX_REPEATS, help="Timed runs of the reference."),
    seed: int = typer.Option(0, help="Seed of the synthetic scene's clutter."),
    strategy: str = typer.Option("reach", "--strategy",
                                 help="paper: time the paper's strategy only; reach: also time the "
                                      "reach strategy on the same frame and report its ratio."),
    first_call: bool = typer.Option(True, "--first-call/--no-first-call",
                                    help="Also time each strategy's first plan in a fresh process."),
    profile: bool = typer.Option(False, "--profile",
                                 help="Also profile the reach strategy per scene size (warm, and the "
                                      "first plan of a fresh process): where its time goes."),
    as_json: bool = JSON_OPTION,
    robot: str = ROBOT_OPTION,
) -> None:
    """Time plan_placements on a 307,200-point scene against the per-try reference."""
    from rich.table import Table

    from base_placement.benchmark.run import (
        GOAL_MAX_FIRST_EXTRA_S,
        GOAL_MAX_RATIO_VS_ONE_PASS,
        GOAL_MAX_REACH_VS_ONE_PASS,
        GOAL_MAX_REACH_RATIO,
        GOAL_SPEEDUP_VS_REFERENCE,
        run_benchmark,
    )
    from base_placement.core.errors import InvalidParameterError
    from base_placement.core.params import STRATEGIES

    from base_placement.robots import load_reach_model, load_robot

    GOAL_TEXT = {"reach_vs_paper": f"warm <= {GOAL_MAX_REACH_RATIO:g}x the paper's (640 x 480)",
                 "reach_vs_one_pass": f"warm <= {GOAL_MAX_REACH_VS_ONE_PASS:g}x one pass (640 x 480)",
                 "first_call": f"first plan of a process <= {GOAL_MAX_FIRST_EXTRA_S * 1e3:g} ms slower than warm"}
    if strategy not in STRATEGIES:
        raise InvalidParameterError(f"--strategy must be one of {', '.join(STRATEGIES)}, got {strategy!r}")
    robot_profile = load_robot(robot, "--robot")
    reach_map = load_reach_model(robot_profile) if strategy == "reach" else None
    with err.status("benchmarking") as status:
        result = run_benchmark(repeats=repeats, reference_repeats=reference_repeats, seed=seed,
                               progress=lambda msg: status.update(msg), reach=strategy == "reach",
                               robot=robot_profile, reach_map=reach_map, robot_source=str(robot),
                               first_call=first_call, profile=profile)
    if as_json:
        print_json({**result.as_dict(), "robot": robot_profile.as_dict()})
    else:
        table = Table(title=f"plan_placements on {result.points:,} points "
                            f"({result.directions} directions, {result.tries} tries)")
        table.add_column("what")
        table.add_column("median", justify="right")
        table.add_column("ratio", justify="right")
        table.add_row("one pass (rigid transform of all points)", f"{result.one_pass_s * 1e3:.2f} ms", "1.0x")
        table.add_row("plan_placements", f"{result.planner_s * 1e3:.2f} ms",
                      f"{result.ratio_vs_one_pass:.1f}x one pass (goal <= {GOAL_MAX_RATIO_VS_ONE_PASS:g}x)")
        if result.reference_s is not None:
            table.add_row("reference (per try, full-cloud masks)", f"{result.reference_s * 1e3:.1f} ms",
                          f"planner {result.speedup_vs_reference:.1f}x faster (goal >= {GOAL_SPEEDUP_VS_REFERENCE:g}x)")
        if result.reach_s is not None:
            table.add_row(f"plan_placements, reach strategy ({result.reach_tries} tries, "
                          f"{result.reach_checked} checked for reach)",
                          f"{result.reach_s * 1e3:.2f} ms",
                          f"{result.reach_ratio:.2f}x the paper's strategy (goal <= {GOAL_MAX_REACH_RATIO:g}x)")
        out.print(table)
        if result.scenes:
            out.print(_scenes_table(result))
        for t in result.scenes:
            if t.stages_warm:
                out.print(_stages_table(f"reach strategy, {t.name} scene ({t.points:,} points), warm: "
                                        "the plan's stages", t.stages_warm))
            for when, rows in (("warm", t.profile_warm), ("first plan of a process", t.profile_first)):
                if rows:
                    out.print(_profile_table(f"reach strategy, {t.name} scene ({t.points:,} points), {when}", rows))
        same = {True: "yes", False: "NO", None: "none (the reference is for a round base)"}[result.equal]
        out.print(f"robot {robot_profile.name}; results equal to the reference: {same}; "
                  f"goals met: {'yes' if result.goals_met else 'no'}")
        for goal, met in result.reach_goals.items():
            out.print(f"default strategy goal {GOAL_TEXT[goal]}: {'met' if met else 'NOT met'}")
    if result.equal is False:
        fail("the planner's result differs from the reference implementation")
        raise typer.Exit(EXIT_FAILED)


def _scenes_table(result):
    """The default strategy beside the paper's, per scene size: warm and first-call figures."""
    from rich.table import Table

    table = Table(title="default (reach) strategy beside the paper's, per scene size")
    for col in ("scene", "points", "one pass", "paper warm", "reach warm", "reach / paper",
                "reach / one pass", "paper first", "reach first", "reach first - warm", "robot set-up"):
        table.add_column(col, justify="right")
    for t in result.scenes:
        def first(doc):
            return "-" if doc is None else f"{doc['first_s'] * 1e3:.1f} ms"
        extra = t.first_extra_s
        table.add_row(t.name, f"{t.points:,}", f"{t.one_pass_s * 1e3:.2f} ms", f"{t.paper_s * 1e3:.2f} ms",
                      f"{t.reach_s * 1e3:.2f} ms", f"{t.reach_vs_paper:.2f}x", f"{t.reach_vs_one_pass:.1f}x",
                      first(t.paper_first), first(t.reach_first),
                      "-" if extra is None else f"{extra * 1e3:+.1f} ms",
                      "-" if t.reach_first is None else f"{t.reach_first['setup_s'] * 1e3:.1f} ms")
    return table


def _stages_table(title: str, rows: list[dict]):
    """A plan's stages (each function with all it calls): ms per plan (under the profiler) and share."""
    return _share_table(title, rows, "stage", "stage (function and all it calls)")


def _profile_table(title: str, rows: list[dict]):
    """A profile's functions by own time: ms per plan (under the profiler) and share."""
    return _share_table(title, rows, "function", "function (own time)")


def _share_table(title: str, rows: list[dict], key: str, heading: str):
    """Rows of ``key`` (named ``heading``), each with its ms per plan and share of the plan."""
    from rich.table import Table

    table = Table(title=title)
    table.add_column(heading)
    table.add_column("ms / plan", justify="right")
    table.add_column("share", justify="right")
    for row in rows:
        table.add_row(row[key], f"{row['ms']:.2f}", f"{row['share'] * 100:.0f} %")
    return table
