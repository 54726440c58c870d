"""ROS tests. Outside CI they skip when the ROS Python packages are missing (a venv not made by
``make setup``); under CI (``CI`` set) a missing package is a failure, never a skip."""

import importlib
import os

import pytest


def requires(*modules: str) -> None:
    """Import ``modules`` or skip the calling test module (fail it under CI)."""
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            message = (f"{name} is not importable ({exc}); run `make setup` (the venv must come "
                       "from /usr/bin/python3 with --system-site-packages and Debian's ROS packages)")
            if os.environ.get("CI"):
                pytest.fail(message, pytrace=False)
            pytest.skip(message, allow_module_level=True)
