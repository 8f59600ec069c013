"""Shared fixtures of the bulletfem pytest suite (tests/python, issue 15).

CTest (Python.Pytest) sets PYTHONPATH to the build tree's module folder and BULLETFEM_BUILD_DIR
to the build tree, so the C++ executables the tests compare against (beam_sag, femplan) are
found there. Run by hand: PYTHONPATH=build/python /usr/bin/python3 -m pytest -q tests/python
"""
import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENES = REPO / "data" / "scenes"


def build_dir():
    return pathlib.Path(os.environ.get("BULLETFEM_BUILD_DIR", REPO / "build"))


def executable(relative):
    """A C++ executable of the build tree, or skip the test when it is not built."""
    path = build_dir() / relative
    if not path.exists():
        pytest.skip(f"{path} not built")
    return str(path)


@pytest.fixture
def scenes():
    return SCENES


@pytest.fixture
def repo():
    return REPO


@pytest.fixture
def scratch(tmp_path):
    yield tmp_path
    shutil.rmtree(tmp_path, ignore_errors=True)
