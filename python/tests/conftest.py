"""Shared fixtures of the Python API's tests (run by ctest: python_api)."""
import os
import subprocess

import pytest

SOURCE_DIR = os.environ.get("SUSPFTC_SOURCE_DIR",
                            os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
SUSPD = os.environ.get("SUSPFTC_SUSPD", "")


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR


@pytest.fixture(scope="session")
def suspd():
    """The daemon, for the tests that compare the API with the command line."""
    if not SUSPD or not os.access(SUSPD, os.X_OK):
        pytest.fail("SUSPFTC_SUSPD does not name the built suspd (ctest sets it)")

    count = [0]

    def run(*args, timeout=120):
        # A vehicle id of its own: another test's suspd on the same domain keeps car1.
        if "--campaign" not in args and "--vehicle" not in args:
            count[0] += 1
            args = (*args, "--vehicle", f"pytest{os.getpid()}x{count[0]}")
        env = dict(os.environ)
        env.setdefault("CYCLONEDDS_URI", "file://" + os.path.join(SOURCE_DIR, "scripts",
                                                                  "dds-loopback.xml"))
        return subprocess.run([SUSPD, *args], capture_output=True, text=True, timeout=timeout,
                              env=env)
    return run
