"""Shared fixtures: the oldexctl binary and a scratch directory."""

import os
import shutil
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "testing"))
import processes  # noqa: E402  (tests/testing/processes.py)


@pytest.fixture
def oldexctl():
    path = os.environ.get("OLDEXCTL")
    if not path or not shutil.which(path):
        pytest.fail("OLDEXCTL must name the oldexctl binary (ctest sets it)")
    return path


@pytest.fixture
def server(tmp_path):
    """A real oldex-server on a free loopback port (its address), stopped afterwards."""
    proc, address = start_server(tmp_path, "data")
    try:
        yield address
    finally:
        stop_server(proc)


@pytest.fixture
def postgres():
    """A real PostgreSQL server on a free loopback port (its URI), as tests/testing/
    postgres_cluster.h starts one: Debian's binaries, run as the postgres user when root."""
    import glob
    import pwd
    import socket
    import subprocess
    import time

    bins = sorted(glob.glob("/usr/lib/postgresql/*/bin/postgres"))
    if not bins:
        pytest.fail("no PostgreSQL server under /usr/lib/postgresql (apt-get install postgresql)")
    import pathlib
    import tempfile

    bin_dir = os.path.dirname(bins[-1])
    # Not under pytest's tmp_path: the postgres user cannot enter root's private directory.
    base = pathlib.Path(tempfile.mkdtemp(prefix="oldex_pg_"))
    (base / "data").mkdir()
    user = None
    if os.geteuid() == 0:
        user = "postgres"
        entry = pwd.getpwnam(user)
        for p in (base, base / "data"):
            os.chown(p, entry.pw_uid, entry.pw_gid)
    done = subprocess.run([f"{bin_dir}/initdb", "-D", str(base / "data"), "-U", "postgres",
                           "--auth=trust", "--no-sync", "-E", "UTF8"], user=user,
                          capture_output=True, text=True, timeout=120, check=False)
    if done.returncode != 0:
        pytest.fail(f"initdb failed: {done.stdout}{done.stderr}")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    log = open(base / "postgres.log", "w")
    proc = subprocess.Popen([f"{bin_dir}/postgres", "-D", str(base / "data"), "-p", str(port),
                             "-k", str(base), "-c", "listen_addresses=127.0.0.1"],
                            user=user, stdout=log, stderr=log)
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    pytest.fail("postgres did not start: " + (base / "postgres.log").read_text())
                time.sleep(0.05)
        time.sleep(0.3)  # the port opens before the server takes connections
        yield f"postgresql://postgres@127.0.0.1:{port}/postgres"
    finally:
        processes.stop(proc)
        log.close()
        shutil.rmtree(base, ignore_errors=True)


def start_server(tmp_path, name, *flags):
    """oldex-server with `flags` on a free loopback port: (process, address)."""
    binary = os.environ.get("OLDEX_SERVER_BIN")
    if not binary or not shutil.which(binary):
        pytest.fail("OLDEX_SERVER_BIN must name the oldex-server binary (ctest sets it)")
    try:
        return processes.start_listening([binary, "--listen", "127.0.0.1:0", "--data-dir",
                                          str(tmp_path / name), *flags])
    except processes.StartError as e:
        pytest.fail(str(e))


def stop_server(proc):
    processes.stop(proc)
