"""Real processes for the Python tests (tests/python, tests/web): start a program that prints
'listening on ADDRESS', and stop one, each with a deadline."""

import os
import shutil
import subprocess
import threading


class StartError(Exception):
    """A program did not come up; the message says which and how it ended."""


def binary(var):
    """The program the environment variable `var` names (ctest sets it)."""
    path = os.environ.get(var)
    if not path or not shutil.which(path):
        raise StartError(f"{var} must name the binary (ctest sets it)")
    return path


def start_listening(argv, env=None, stderr=subprocess.DEVNULL, within=30):
    """Starts `argv` and waits up to `within` seconds for its 'listening on ADDRESS' line:
    (process, ADDRESS).  Its later output is drained, so it never blocks on a full pipe."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=stderr, text=True, env=env)
    found = threading.Event()
    address = {}

    def read():
        for line in proc.stdout:
            if not found.is_set() and line.startswith("listening on "):
                address["value"] = line.split()[-1]
                found.set()
        found.set()

    threading.Thread(target=read, daemon=True).start()
    found.wait(timeout=within)  # never a wait that cannot end
    if "value" not in address:
        proc.kill()
        proc.wait()
        raise StartError(f"{argv[0]} did not say 'listening on' within {within} s "
                         f"(exit {proc.returncode})")
    return proc, address["value"]


def stop(proc, within=30):
    """SIGTERM, then SIGKILL after `within` seconds; returns the exit code."""
    if proc.poll() is None:
        proc.terminate()
    try:
        return proc.wait(timeout=within)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()
