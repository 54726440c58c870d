"""Engines: the Ray address is checked for form before anything runs, a dead or silent address
fails within the time-out naming it, nothing is written into --out before the engine is up, and
SIGTERM stops a Ray campaign promptly."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from base_placement.campaign.engines import (
    EngineUnavailableError,
    RayAddress,
    check_engine,
    open_engine,
    parse_ray_address,
)
from base_placement.campaign.runner import run_campaign
from base_placement.campaign.spec import CampaignSpec
from base_placement.core.errors import InvalidParameterError
from tests.campaign.fake_trial import fake_trial

ROOT = Path(__file__).resolve().parents[2]
SPEC = CampaignSpec(cells=((0, 0),), trials=1)


@pytest.mark.parametrize("text, parsed", [
    ("auto", RayAddress("auto")), ("local", RayAddress("local")),
    ("127.0.0.1:6379", RayAddress("127.0.0.1:6379", "127.0.0.1", 6379)),
    ("head-node.cluster.local:6379", RayAddress("head-node.cluster.local:6379", "head-node.cluster.local", 6379)),
    ("ray://10.0.0.5:10001", RayAddress("ray://10.0.0.5:10001", "10.0.0.5", 10001)),
    ("[::1]:6379", RayAddress("[::1]:6379", "::1", 6379)),
])
def test_address_forms_that_are_accepted(text, parsed):
    assert parse_ray_address(text) == parsed


@pytest.mark.parametrize("text", ["garbage", "", ":", "host:", ":6379", "host:0", "host:65536",
                                  "host:port", "ray://", "http://host:6379", "ho st:1", "::1:6379",
                                  "[nothost]:1", "-host:1", "host:1:2", "host:+5"])
def test_address_forms_that_are_refused(text):
    with pytest.raises(InvalidParameterError, match="--address must be host:port"):
        parse_ray_address(text)


def test_check_engine_refuses_without_contacting_anything():
    with pytest.raises(InvalidParameterError, match="--engine"):
        check_engine("spark", None, 1)
    with pytest.raises(InvalidParameterError, match="--address is for --engine ray"):
        check_engine("local", "127.0.0.1:6379", 1)
    with pytest.raises(InvalidParameterError, match="--workers"):
        check_engine("local", None, 0)
    check_engine("ray", "10.255.255.1:6379", 1)  # form only: an unroutable address passes here


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _Listener:
    """A TCP server on localhost that accepts and then says nothing, or ``reply`` bytes."""

    def __init__(self, reply: bytes | None = None) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.port = self.sock.getsockname()[1]
        self.reply, self.conns = reply, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(conn)
            if self.reply is not None:
                conn.sendall(self.reply)

    def close(self) -> None:
        for c in self.conns:
            c.close()
        self.sock.close()


@pytest.fixture()
def listener(request):
    server = _Listener(getattr(request, "param", None))
    yield server
    server.close()


def test_nothing_listening_fails_at_once_naming_the_address(tmp_path):
    pytest.importorskip("ray")
    address = f"127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    with pytest.raises(EngineUnavailableError, match=f"--address {address}: no Ray cluster answers there"):
        run_campaign(SPEC, tmp_path / "out", engine="ray", address=address, trial_fn=fake_trial)
    assert time.monotonic() - t0 < 5
    assert not (tmp_path / "out").exists()  # --out only once the engine is up


def test_a_silent_listener_fails_within_the_time_out(listener):
    pytest.importorskip("ray")
    t0 = time.monotonic()
    with pytest.raises(EngineUnavailableError, match=r"no Ray cluster answered within 0\.5 s"):
        with open_engine("ray", f"127.0.0.1:{listener.port}", connect_timeout=0.5):
            pass
    assert time.monotonic() - t0 < 3


@pytest.mark.parametrize("listener", [b"HTTP/1.1 400 Bad Request\r\n\r\n"], indirect=True)
def test_a_server_that_is_not_ray_is_named_as_such(listener):
    pytest.importorskip("ray")
    with pytest.raises(EngineUnavailableError, match="not a Ray cluster"):
        with open_engine("ray", f"127.0.0.1:{listener.port}", connect_timeout=2):
            pass


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT),
                                                          os.environ.get("PYTHONPATH", "")])}


def test_sigterm_while_connecting_stops_the_cli_at_once(tmp_path, listener):
    pytest.importorskip("ray")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "base_placement.cli.main", "sim", "experiment",
                             "--engine", "ray", "--address", f"127.0.0.1:{listener.port}",
                             "--cells", "0,0", "--trials", "1", "--out", str(out)],
                            env=_env(), cwd=tmp_path, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not listener.conns:  # the probe is waiting for an answer
        time.sleep(0.05)
    assert listener.conns, "the CLI never contacted the address"
    os.kill(proc.pid, signal.SIGTERM)
    t0 = time.monotonic()
    proc.wait(timeout=10)
    assert time.monotonic() - t0 < 2
    assert not out.exists()


INTERRUPTIBLE = """
import sys
from base_placement.campaign.runner import run_campaign
from base_placement.campaign.spec import CampaignSpec
from tests.campaign.fake_trial import fake_trial
try:
    run_campaign(CampaignSpec(trials=5), sys.argv[1], engine="ray", workers=1, trial_fn=fake_trial)
except KeyboardInterrupt:
    sys.exit(130)
"""


def test_sigterm_stops_a_ray_campaign_promptly(tmp_path):
    pytest.importorskip("ray")
    script, out = tmp_path / "run.py", tmp_path / "out"
    script.write_text(INTERRUPTIBLE)
    proc = subprocess.Popen([sys.executable, str(script), str(out)], env={**_env(), "FAKE_TRIAL_DELAY": "0.2"},
                            cwd=ROOT, start_new_session=True)
    results = out / "results.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not results.exists() or results.read_text().count("\n") < 2):
        time.sleep(0.05)
    assert results.exists(), "the campaign never started"
    os.kill(proc.pid, signal.SIGTERM)
    t0 = time.monotonic()
    try:
        code = proc.wait(timeout=30)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # Ray's helpers, should any outlive the driver
    assert code == 130 and time.monotonic() - t0 < 10
    assert 2 <= results.read_text().count("\n") < 60
