"""A fast stand-in for the simulated trial, for tests of the campaign machinery (engines,
resume, summaries): a deterministic function of the trial's seed, optionally slow."""

import os
import time


def fake_trial(spec, key) -> dict:
    delay = float(os.environ.get("FAKE_TRIAL_DELAY", "0"))
    if delay:
        time.sleep(delay)
    success = (key.seed % 3 != 0) if key.approach != "baseline" else (key.seed % 4 == 0)
    return {**key.as_dict(), "scenario": spec.scenario, "success": success,
            "failure_reason": None if success else ("unreachable" if key.seed % 2 else "dropped"),
            "attempts": 1 + key.seed % 2, "timings_s": {"total": delay}, "wall_s": delay}
