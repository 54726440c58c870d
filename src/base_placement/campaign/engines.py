"""Where a campaign's trials run: in this process, in local worker processes, or as Ray tasks.

Every engine calls :func:`~base_placement.campaign.trial.run_trial` on the same (spec, key)
pairs and yields records as trials finish; seeds live in the keys, so results are the same
whichever engine and however many workers run them.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from base_placement.campaign.spec import CampaignSpec, TrialKey
from base_placement.campaign.trial import run_trial
from base_placement.core.errors import InvalidParameterError

ENGINES = ("local", "ray")

#: A trial function: (spec, key) -> record. Module-level, so worker processes can import it.
TrialFn = Callable[[CampaignSpec, TrialKey], dict]


def run_local(spec: CampaignSpec, keys: Sequence[TrialKey], workers: int,
              trial_fn: TrialFn = run_trial) -> Iterator[dict]:
    """Records of ``keys``, in this process (``workers == 1``) or a pool of spawned processes."""
    if workers <= 1 or len(keys) <= 1:
        for key in keys:
            yield trial_fn(spec, key)
        return
    # spawn, not fork: each worker starts clean (MuJoCo's GL context, Open3D's threads)
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        pending = {pool.submit(trial_fn, spec, k) for k in keys}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield fut.result()
        finally:
            for fut in pending:
                fut.cancel()


def run_ray(spec: CampaignSpec, keys: Sequence[TrialKey], address: str | None,
            workers: int, trial_fn: TrialFn = run_trial) -> Iterator[dict]:
    """Records of ``keys`` as Ray tasks, on the cluster at ``address`` (None: a local instance
    with ``workers`` CPUs, started and stopped here)."""
    try:
        import ray
    except ImportError:
        raise InvalidParameterError(
            "--engine ray needs Ray: pip install 'base-placement[ray]' (or pip install ray)") from None
    started = not ray.is_initialized()
    if started:
        kwargs = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(num_cpus=max(1, workers), **kwargs)
    try:
        task = ray.remote(num_cpus=1)(trial_fn)
        pending = [task.remote(spec, k) for k in keys]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()
