"""A campaign's output directory: the manifest, the fsynced JSONL of finished trials, resume.

``manifest.json`` records the spec's settings and fingerprint; ``results.jsonl`` holds one line
per finished trial, appended, flushed and fsynced as each ends, so killing the process loses at
most the trials that were running. Resuming keeps the complete lines (a torn last line is cut
off) and refuses a directory holding a run with other settings.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from base_placement.campaign.spec import CampaignSpec
from base_placement.core.errors import FileFormatError, InvalidParameterError

MANIFEST = "manifest.json"
RESULTS = "results.jsonl"


def record_key(record: dict) -> tuple[str, str, int]:
    return (record["approach"], record["unit"], int(record["trial"]))


def check_out_dir(out: Path, spec: CampaignSpec, resume: bool) -> None:
    """Refuse ``out`` when it holds another campaign, or this one without ``resume``. Writes nothing."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FileFormatError(f"--out {out} exists and is not a directory")
    manifest, results = out / MANIFEST, out / RESULTS
    if manifest.is_file():
        try:
            theirs = json.loads(manifest.read_text(encoding="utf-8"))
        except (ValueError, UnicodeDecodeError):
            raise FileFormatError(f"--out {out}: {MANIFEST} is not a campaign manifest") from None
        if theirs.get("fingerprint") != spec.fingerprint():
            diff = _first_difference(theirs.get("settings", {}), spec.settings())
            raise InvalidParameterError(
                f"--out {out} holds a campaign with other settings ({diff}); use another --out")
        if results.is_file() and results.stat().st_size > 0 and not resume:
            raise InvalidParameterError(
                f"--out {out} already holds results of this campaign; pass --resume to continue it "
                "or choose another --out")
    elif results.is_file():
        raise InvalidParameterError(f"--out {out} holds {RESULTS} but no {MANIFEST}; use another --out")


def _first_difference(a: dict, b: dict) -> str:
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            return f"{k}: {a.get(k)!r} there, {b.get(k)!r} now"
    return "format version"


def open_store(out: Path, spec: CampaignSpec) -> list[dict]:
    """Create ``out`` with its manifest (if new) and return the records already finished there."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest = out / MANIFEST
    if not manifest.is_file():
        _atomic_write(manifest, json.dumps({"fingerprint": spec.fingerprint(), "settings": spec.settings()},
                                           indent=2, sort_keys=True) + "\n")
    return read_records(out / RESULTS)


def read_records(path: Path) -> list[dict]:
    """Complete records of a JSONL file; a torn last line (a kill mid-write) is cut off the file."""
    path = Path(path)
    if not path.is_file():
        return []
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if end < len(data):  # torn tail: keep the file to its last complete line
        with open(path, "r+b") as f:
            f.truncate(end)
            f.flush()
            os.fsync(f.fileno())
    records, seen = [], set()
    for n, line in enumerate(data[:end].splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            key = record_key(rec)
        except (ValueError, KeyError, TypeError):
            raise FileFormatError(f"{path}: line {n} is not a trial record") from None
        if key not in seen:
            seen.add(key)
            records.append(rec)
    return records


class ResultWriter:
    """Appends records to ``results.jsonl``, each flushed and fsynced before the next."""

    def __init__(self, path: Path) -> None:
        self._file = open(path, "a", encoding="utf-8")

    def write(self, record: dict) -> None:
        self._file.write(json.dumps(record, sort_keys=True) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


def rewrite_sorted(path: Path, records: list[dict]) -> None:
    """Replace ``results.jsonl`` by ``records`` in canonical order (atomically)."""
    _atomic_write(path, "".join(json.dumps(r, sort_keys=True) + "\n" for r in records))


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
