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
