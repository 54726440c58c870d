"""Where a campaign's trials run: in this process, in local worker processes, or as Ray tasks.

Every engine calls :func:`~base_placement.campaign.trial.run_trial` on the same (spec, key)
pairs and yields records as trials finish; seeds live in the keys, so results are the same
whichever engine and however many workers run them.

:func:`check_engine` checks the engine's settings without touching anything (the CLI calls it
with the other inputs); :func:`open_engine` brings the engine up (for Ray: connects, within a
bounded time, or fails naming the address) before the campaign writes anything.
"""

from __future__ import annotations

import contextlib
import ipaddress
import multiprocessing
import os
import re
import signal
import socket
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass

from base_placement.campaign.spec import CampaignSpec, TrialKey
from base_placement.campaign.trial import run_trial
from base_placement.core.errors import BasePlacementError, InvalidParameterError

ENGINES = ("local", "ray")

#: Seconds to reach a Ray cluster (the TCP probe, then Ray's own handshake) before giving up.
CONNECT_TIMEOUT_S = 10.0
#: Seconds between checks for a finished Ray task (keeps the process responsive to signals).
POLL_S = 0.5

#: A trial function: (spec, key) -> record. Module-level, so worker processes can import it.
TrialFn = Callable[[CampaignSpec, TrialKey], dict]
#: A started engine: (spec, keys, trial function) -> records as trials finish.
Engine = Callable[[CampaignSpec, Sequence[TrialKey], TrialFn], Iterator[dict]]

_HOST = re.compile(r"^(?=.{1,253}$)[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
                   r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*$")
ADDRESS_FORMS = "host:port, ray://host:port, auto or local"


class EngineUnavailableError(BasePlacementError):
    """The engine cannot be brought up: no Ray cluster answers at the address given."""


@dataclass(frozen=True)
class RayAddress:
    """A ``--address`` for Ray: ``text`` as given; ``host``/``port`` for a cluster to connect to
    (None for ``auto``, which Ray resolves itself, and ``local``, a new local instance)."""

    text: str
    host: str | None = None
    port: int | None = None


def parse_ray_address(address: str) -> RayAddress:
    """``address`` checked for form only (no network): host:port, ray://host:port, auto or local.

    The host is a name or an IP address (IPv6 in brackets); the port an integer in 1..65535.
    """
    text = address.strip()
    if text in ("auto", "local"):
        return RayAddress(text)
    rest = text[len("ray://"):] if text.startswith("ray://") else text
    host, sep, port = rest.rpartition(":")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
        valid_host = _is_ip(host, 6)
    else:
        valid_host = bool(_HOST.match(host)) or _is_ip(host, 4)
    if not (sep and valid_host and port.isdigit() and 1 <= int(port) <= 65535):
        raise InvalidParameterError(f"--address must be {ADDRESS_FORMS} (port 1-65535), got {address!r}")
    return RayAddress(text, host, int(port))


def _is_ip(host: str, version: int) -> bool:
    try:
        return ipaddress.ip_address(host).version == version
    except ValueError:
        return False


def check_engine(engine: str, address: str | None, workers: int) -> None:
    """Refuse a bad ``--engine``, ``--address`` or ``--workers`` (form only: nothing is contacted)."""
    if engine not in ENGINES:
        raise InvalidParameterError(f"--engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 1):
        raise InvalidParameterError(f"--workers must be a positive integer, got {workers!r}")
    if address is not None:
        if engine != "ray":
            raise InvalidParameterError("--address is for --engine ray")
        parse_ray_address(address)


@contextlib.contextmanager
def open_engine(engine: str, address: str | None = None, workers: int = 1,
                connect_timeout: float = CONNECT_TIMEOUT_S) -> Iterator[Engine]:
    """The engine, up and ready for the block (Ray: connected, or a local instance started; it
    is shut down after). Raises :class:`EngineUnavailableError` when no cluster answers at
    ``address`` within ``connect_timeout`` seconds."""
    check_engine(engine, address, workers)
    if engine == "local":
        yield lambda spec, keys, trial_fn=run_trial: run_local(spec, keys, workers, trial_fn)
        return
    target = parse_ray_address(address) if address else RayAddress("local")
    if target.text != "local":
        _bound_ray_handshake(connect_timeout)
    ray = _import_ray()
    started = not ray.is_initialized()
    if started:
        _connect_ray(ray, target, workers, connect_timeout)
    try:
        with _sigterm_interrupts():
            yield lambda spec, keys, trial_fn=run_trial: _ray_records(ray, spec, keys, trial_fn)
    finally:
        if started:
            ray.shutdown()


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


def _import_ray():  # noqa: ANN202 - the ray module
    try:
        import ray
    except ImportError:
        raise InvalidParameterError(
            "--engine ray needs Ray: pip install 'base-placement[ray]' (or pip install ray)") from None
    return ray


def _bound_ray_handshake(timeout: float) -> None:
    """Ray's handshake with a cluster retries for minutes; bound its steps to about ``timeout``
    in all (read when Ray starts up, so set before importing it; a user's own settings win)."""
    step = str(max(1, int(timeout // 3)))
    for name, value in (("RAY_gcs_rpc_server_connect_timeout_s", step),
                        ("RAY_py_gcs_connect_timeout_s", step), ("RAY_gcs_server_port_wait_time_s", "1")):
        os.environ.setdefault(name, value)


def _connect_ray(ray, address: RayAddress, workers: int, timeout: float) -> None:  # noqa: ANN001
    """``ray.init``: a local instance with ``workers`` CPUs (``local``) or the cluster at
    ``address``, probed first over TCP so that a dead address fails in ``timeout`` s, not minutes."""
    kwargs = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
    if address.text == "local":
        ray.init(address="local", num_cpus=max(1, workers), **kwargs)
        return
    if address.host is not None:
        _probe(address, timeout)
    from base_placement.io.quiet import captured_c_output

    try:
        with captured_c_output():  # Ray's C++ retry warnings; our message says what failed
            ray.init(address=address.text, **kwargs)
    except (ConnectionError, TimeoutError) as exc:
        raise EngineUnavailableError(f"--address {address.text}: no Ray cluster answered "
                                     f"({_first_line(exc)})") from None
    except Exception as exc:
        if type(exc).__name__ != "AuthenticationError":
            raise
        raise EngineUnavailableError(f"--address {address.text}: the Ray cluster refused this client "
                                     f"({_first_line(exc)})") from None


#: An HTTP/2 client's connection preface and an empty SETTINGS frame: a gRPC server (Ray's GCS
#: and its client server speak gRPC) answers with a SETTINGS frame of its own.
_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"
_H2_SETTINGS = 0x04


def _probe(address: RayAddress, timeout: float) -> None:
    """Check that a gRPC server (a Ray cluster) answers at the address within ``timeout`` s, or
    raise naming the address and why not. Plain socket calls: a signal stops them at once.

    With TLS (``RAY_USE_TLS``) only the TCP connection is checked.
    """
    host, port = address.host, address.port
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            if os.environ.get("RAY_USE_TLS", "0").lower() in ("1", "true"):
                return
            sock.sendall(_H2_PREFACE)
            header = _read_exactly(sock, 9)
    except socket.timeout:
        raise EngineUnavailableError(
            f"--address {address.text}: no Ray cluster answered within {timeout:g} s") from None
    except OSError as exc:
        raise EngineUnavailableError(
            f"--address {address.text}: no Ray cluster answers there ({exc.strerror or exc})") from None
    if len(header) < 9 or header[3] != _H2_SETTINGS:
        raise EngineUnavailableError(
            f"--address {address.text}: something answers there, but not a Ray cluster (no gRPC)")


def _read_exactly(sock: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            break
        data += chunk
    return data


def _first_line(exc: BaseException) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def _ray_records(ray, spec: CampaignSpec, keys: Sequence[TrialKey], trial_fn: TrialFn) -> Iterator[dict]:  # noqa: ANN001
    task = ray.remote(num_cpus=1)(_call_trial)  # any picklable trial_fn (a partial too)
    pending = [task.remote(trial_fn, spec, k) for k in keys]
    try:
        while pending:  # short waits: a signal is handled within POLL_S
            done, pending = ray.wait(pending, num_returns=1, timeout=POLL_S)
            for ref in done:
                yield ray.get(ref)
    finally:
        for ref in pending:
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=True)


def _call_trial(trial_fn: TrialFn, spec: CampaignSpec, key: TrialKey) -> dict:
    """One trial, as a Ray task (Ray's remote functions must be plain functions)."""
    return trial_fn(spec, key)


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt meanwhile (as SIGINT does), so Ray is shut down and the
    CLI reports "interrupted"; Ray's own handler would only exit once its blocking call returns."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):  # noqa: ANN001, ARG001
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)
