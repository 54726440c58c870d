"""``base-placement sim experiment``: experiment campaigns over approaches, scenarios and faults."""

from __future__ import annotations

import functools
import os
from pathlib import Path

import typer
from rich.table import Table

from base_placement.cli.options import (
    BASE_SLACK_OPTION,
    CONFIG_OPTION,
    DEPTH_NOISE_OPTION,
    SIM_ROBOT_OPTION,
    JSON_OPTION,
    OBJECT_OPTION,
    NO_SECOND_LOOK_OPTION,
    REPLANS_OPTION,
    OPEN_LOOP_OPTION,
    STRATEGY_OPTION,
    PERCEPTION_OPTION,
    SELECT_OPTION,
)
from base_placement.cli.output import err, out, print_json
from base_placement.cli.usage import flag_names
from base_placement.sim.limits import MAX_JITTER

#: Words the campaign's messages use for its options.
EXPERIMENT_FLAGS = {"localization_noise": "--localization-noise", "jitter": "--jitter",
                    "kind": "--object", "seed": "--seed", "trials": "--trials",
                    "depth_noise": "--depth-noise", "nav_failure_rate": "--nav-failure-rate",
                    "base_slack": "--base-slack", "perception": "--perception", "select": "--select",
                    "replans": "--replans"}


def experiment_command(
    scenario: str = typer.Option("paper", "--scenario", metavar="paper|clutter|random", help="paper (the paper's empty table), clutter (items around the target, chairs) or random (a new table and room per scene)."),
    approaches: str = typer.Option("proposed,baseline", "--approaches", metavar="A,B,...", help="Comma list: proposed, baseline, proposed-nocloud, proposed-nomap, proposed-nofallback, proposed+retry, proposed+fine, proposed+reach."),
    cells: str = typer.Option("all", "--cells", metavar="all|X,Y;X,Y", help="Cells of the paper and clutter scenarios: all, or cells as X,Y separated by ';' (one cell: 0,3)."),
    scenes: int = typer.Option(100, "--scenes", min=1, help="Scenes of the random scenario."),
    trials: int = typer.Option(5, "--trials", min=1, max=10_000, help="Trials per cell (or scene) and approach (the paper: 5)."),
    seed: int = typer.Option(0, "--seed", help="Campaign seed; each trial's seed derives from it, the scenario, the cell or scene and the trial index (shared by the approaches: paired)."),
    localization_noise: tuple[float, float] = typer.Option((0.02, 0.02), "--localization-noise", metavar="M RAD", help="Std of the final-pose error after navigation: metres, radians."),
    jitter: float = typer.Option(0.03, "--jitter", min=0.0, max=MAX_JITTER, help="Half-width (m) of the object's seeded offset within its cell."),
    object_kind: str = OBJECT_OPTION,
    depth_noise: str | None = DEPTH_NOISE_OPTION,
    robot: str = SIM_ROBOT_OPTION,
    perception: str = PERCEPTION_OPTION,
    select: str = SELECT_OPTION,
    open_loop: bool = OPEN_LOOP_OPTION,
    no_second_look: bool = NO_SECOND_LOOK_OPTION,
    replans: int = REPLANS_OPTION,
    nav_failure_rate: float = typer.Option(0.0, "--nav-failure-rate", min=0.0, max=1.0, help="Each navigation goal fails with this probability (seeded)."),
    base_slack: float = BASE_SLACK_OPTION,
    config_path: Path | None = CONFIG_OPTION,
    strategy: str | None = STRATEGY_OPTION,
    workers: int = typer.Option(os.cpu_count() or 1, "--workers", min=1, max=256, help="Parallel worker processes (default: the CPU count); results do not depend on it."),
    engine: str = typer.Option("local", "--engine", metavar="local|ray", help="local (processes on this machine) or ray (Ray tasks; pip install 'base-placement[ray]')."),
    address: str | None = typer.Option(None, "--address", help="Ray cluster for --engine ray: host:port, ray://host:port, auto or local (default: a local Ray instance started here)."),
    resume: bool = typer.Option(False, "--resume", help="Continue an interrupted run in the same --out: finished trials are kept."),
    out_dir: Path = typer.Option(Path("out/experiment"), "--out", help="Directory for results.jsonl, summary.json, table.md, heatmap.png."),
    record_failures: Path | None = typer.Option(None, "--record-failures", help="Write a Foxglove recording (.mcap, named after the trial's seed) of every failed trial into this directory."),
    record_trials: int = typer.Option(0, "--record-trials", min=0, max=10_000, help="Also record the first N trials (canonical order), failed or not (into --record-failures, else OUT/recordings)."),
    as_json: bool = JSON_OPTION,
) -> None:
    """Experiment campaigns in simulation: approaches x scenario x cells/scenes x trials, paired seeds."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from base_placement.campaign.approaches import parse_approaches
    from base_placement.campaign.engines import check_engine
    from base_placement.campaign.runner import run_campaign
    from base_placement.campaign.scenarios import parse_cells
    from base_placement.campaign.spec import CampaignSpec
    from base_placement.campaign.trial import run_trial
    from base_placement.core.errors import InvalidParameterError
    from base_placement.io import validate as files
    from base_placement.io.config import load_params_dict, params_with_overrides

    with flag_names(EXPERIMENT_FLAGS):
        chosen = parse_approaches(approaches)
        params_with_overrides(config_path, {"strategy": strategy})  # validated now; the spec keeps the plain values
        params = load_params_dict(config_path) if config_path else {}
        if strategy is not None:  # the proposed approach and its ablations (proposed+reach keeps reach)
            params["strategy"] = strategy
        from base_placement.cli.robots import sim_robot_profile

        profile, depth_noise = sim_robot_profile(robot, depth_noise)
        params_with_overrides(config_path, {"strategy": strategy}, base=profile.planner_values())
        from base_placement.pipeline import PERCEPTION_MODES

        if perception not in PERCEPTION_MODES:
            raise InvalidParameterError(
                f"--perception must be one of {', '.join(PERCEPTION_MODES)}, got {perception!r}")
        from base_placement.sim.scene import GraspObject

        GraspObject.of_kind(object_kind, (0.0, 0.0, 0.74))  # names a bad --object
        from base_placement.sim.workflow import DemoConfig

        DemoConfig(localization_noise=tuple(localization_noise), object_jitter=jitter,
                   object_kind=object_kind, depth_noise=depth_noise, select=select,
                   robot=profile.name)  # every trial's checks, now
        spec = CampaignSpec(approaches=tuple(a.name for a in chosen), scenario=scenario,
                            cells=parse_cells(cells) if scenario != "random" else (),
                            scenes=scenes if scenario == "random" else 0, trials=trials, seed=seed,
                            localization_noise=tuple(localization_noise), object_jitter=jitter,
                            depth_noise=depth_noise, nav_failure_rate=nav_failure_rate,
                            base_slack=base_slack,
                            object_kind=object_kind, params=params, robot=profile.name,
                            demo={"perception": perception, "select": select,
                                  **({"open_loop": True} if open_loop else {}),
                                  **({"second_look": False} if no_second_look else {}),
                                  **({"replans": replans} if replans != 1 else {})})
        check_engine(engine, address, workers)  # the address's form; the engine is reached later
        files.output_dir(out_dir, "--out")
        recording = _recording(spec, out_dir, record_failures, record_trials)
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(), console=err, transient=True) as progress:
        task = progress.add_task(f"{spec.scenario} campaign", total=spec.n_trials)

        def advance(rec: dict) -> None:
            verdict = "ok" if rec["success"] else rec["failure_reason"]
            progress.update(task, advance=1,
                            description=f"{rec['unit']} #{rec['trial']} {rec['approach']}: {verdict}")

        trial_fn = {} if recording is None else {"trial_fn": functools.partial(run_trial, recording=recording)}
        result = run_campaign(spec, out_dir, workers=workers, engine=engine, address=address,
                              resume=resume, on_record=advance, **trial_fn)
        if result.resumed:
            progress.update(task, completed=spec.n_trials)
    doc = result.as_dict()
    if recording is not None:
        kept = sorted(str(p) for p in Path(recording.directory).glob("seed*.mcap")) if Path(recording.directory).is_dir() else []
        doc["recordings"] = {"directory": str(recording.directory), "files": kept}
    if as_json:
        print_json(doc)
        return
    _print_summary(result)
    if recording is not None:
        out.print(f"{len(doc['recordings']['files'])} recording(s) in {recording.directory}")


def _recording(spec, out_dir: Path, failures: Path | None, first: int):
    """The campaign's :class:`~base_placement.campaign.recording.TrialRecording` (None: none)."""
    if failures is None and first == 0:
        return None
    from base_placement.campaign.recording import TrialRecording, trial_id
    from base_placement.io import validate as files

    directory = failures if failures is not None else out_dir / "recordings"
    files.output_dir(directory, "--record-failures" if failures is not None else "--record-trials")
    return TrialRecording(directory, failures=failures is not None,
                          first=frozenset(trial_id(k) for k in spec.keys()[:first]))


def _print_summary(result) -> None:
    spec, summary = result.spec, result.summary
    table = Table(title=f"{spec.scenario}: successes per {'scene' if spec.scenario == 'random' else 'cell'} "
                        f"({spec.trials} trials each)")
    table.add_column("cell" if spec.scenario != "random" else "scene")
    for a in spec.approaches:
        table.add_column(a, justify="right")
    if len(spec.units) <= 40:
        for u in spec.units:
            table.add_row(u, *[f"{summary[a]['per_unit'].get(u, {}).get('successes', 0)}/"
                               f"{summary[a]['per_unit'].get(u, {}).get('trials', 0)}" for a in spec.approaches])
    table.add_row("total", *[f"{summary[a]['successes']}/{summary[a]['trials']}" for a in spec.approaches])
    out.print(table)
    for a in spec.approaches:
        s = summary[a]
        lo, hi = s["ci95"]
        reasons = ", ".join(f"{k} {v}" for k, v in s["failure_reasons"].items()) or "none"
        out.print(f"{a}: {s['successes']}/{s['trials']} ({100 * (s['rate'] or 0):.1f} %, 95 % CI "
                  f"{100 * lo:.0f}-{100 * hi:.0f} %); failures: {reasons}")
        oracle = s.get("oracle") or {}
        if oracle.get("asked"):
            out.print(f"  oracle: of {oracle['asked']} no_candidates/unreachable failures, a feasible stand "
                      f"point existed for {oracle['feasible']}, one the navigation accepts for "
                      f"{oracle['avoidable']} (avoidable by the planner), one that also stays feasible "
                      f"under the localisation error for {oracle.get('robust', 0)}")
            if oracle["feasible"] > oracle["avoidable"]:
                out.print(f"  of the feasible ones the navigation would not take, {oracle.get('no_route', 0)} had "
                          f"no route there, {oracle.get('goal_refused', 0)} were refused as goals")
    rate = f", {60 * result.ran / result.wall_s:.1f} trials/min" if result.ran and result.wall_s > 0 else ""
    out.print(f"{result.ran} trials run in {result.wall_s:.1f} s{rate}"
              + (f"; {result.resumed} kept from the earlier run" if result.resumed else ""))
    for f in result.files:
        out.print(f"wrote {f}")
