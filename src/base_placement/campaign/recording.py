"""Which trials of a campaign leave a Foxglove recording, and where (``--record-failures DIR``,
``--record-trials N``).

A trial that may be kept records into a temporary file beside its final name while it runs; when
it ends, the file is renamed to ``seed<SEED>_<approach>_<unit>_<trial>.mcap`` if the trial failed
(with ``failures``) or is one of the ``first`` trials in the campaign's canonical order, and
deleted otherwise. A failure in a 200-trial campaign can then be looked at, not re-run. Recording
changes no result: the trial runs the same, with or without it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from base_placement.campaign.spec import TrialKey


def trial_id(key: TrialKey) -> tuple[str, str, int]:
    return (key.approach, key.unit, key.trial)


@dataclass(frozen=True)
class TrialRecording:
    """Where recordings go (``directory``), whether failed trials keep theirs (``failures``) and
    which trials keep theirs whatever happens (``first``: (approach, unit, trial) ids)."""

    directory: Path
    failures: bool = False
    first: frozenset[tuple[str, str, int]] = field(default_factory=frozenset)

    def wanted(self, key: TrialKey) -> bool:
        """Whether the trial may keep a recording (so it must record while it runs)."""
        return self.failures or trial_id(key) in self.first

    def path(self, key: TrialKey) -> Path:
        unit = key.unit.replace(",", "-")
        return Path(self.directory) / f"seed{key.seed}_{key.approach}_{unit}_{key.trial}.mcap"

    @contextlib.contextmanager
    def session(self, key: TrialKey) -> Iterator[RecordingSession | None]:
        """The trial's recording session (None when it keeps nothing): give its ``recorder`` to
        the run and call :meth:`RecordingSession.finish` with the outcome, or it is dropped."""
        if not self.wanted(key):
            yield None
            return
        from base_placement.record.recorder import Recorder

        final = self.path(key)
        final.parent.mkdir(parents=True, exist_ok=True)
        partial = final.with_name(final.stem + ".partial.mcap")
        session = RecordingSession(Recorder(partial), final, trial_id(key) in self.first, self.failures)
        try:
            yield session
        finally:
            session.recorder.close()
            if session.kept is not None:
                partial.replace(session.kept)
            else:
                partial.unlink(missing_ok=True)


@dataclass
class RecordingSession:
    """One trial's recording: the ``recorder`` to run with, the path it is kept at, and why."""

    recorder: object
    final: Path
    always: bool
    on_failure: bool
    kept: Path | None = None

    def finish(self, success: bool) -> str | None:
        """Keep the recording if the trial's outcome asks for it; returns where (None: dropped)."""
        if self.always or (self.on_failure and not success):
            self.kept = self.final
            return str(self.final)
        return None
