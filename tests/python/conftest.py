"""Shared fixtures: the oldexctl binary and a scratch directory."""

import os
import shutil

import pytest


@pytest.fixture
def oldexctl():
    path = os.environ.get("OLDEXCTL")
    if not path or not shutil.which(path):
        pytest.fail("OLDEXCTL must name the oldexctl binary (ctest sets it)")
    return path


@pytest.fixture
def server(tmp_path):
    """A real oldex-server on a free loopback port (its address), stopped afterwards."""
    import subprocess
    import threading

    binary = os.environ.get("OLDEX_SERVER_BIN")
    if not binary or not shutil.which(binary):
        pytest.fail("OLDEX_SERVER_BIN must name the oldex-server binary (ctest sets it)")
    proc = subprocess.Popen([binary, "--listen", "127.0.0.1:0", "--data-dir",
                             str(tmp_path / "data")], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    found = {}

    def read():
        for line in proc.stdout:
            if line.startswith("listening on "):
                found["address"] = line.split()[-1]
                break

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout=30)  # never a wait that cannot end
    try:
        if "address" not in found:
            pytest.fail(f"oldex-server did not say 'listening on' within 30 s (exit "
                        f"{proc.poll()})")
        yield found["address"]
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
