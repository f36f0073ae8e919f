"""The Python package tests' fixtures the web tests share (a real PostgreSQL)."""

import importlib.util
import os

_spec = importlib.util.spec_from_file_location(
    "oldex_python_conftest", os.path.join(os.path.dirname(__file__), "..", "python", "conftest.py"))
_shared = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_shared)

postgres = _shared.postgres
