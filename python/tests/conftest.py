"""Shared fixtures. CTest sets TG_CLI, TG_MAKE_MODEL, TG_WAV, TG_SOURCE_DIR, TG_PY_BUILD and
PYTHONPATH (python/CMakeLists.txt); a missing variable or module is an error, never a skip."""
import os
import pathlib
import subprocess

import pytest

import transgesture


def env_path(name):
    value = os.environ.get(name)
    assert value, f"environment variable {name} is not set (run through ctest)"
    return pathlib.Path(value)


def pytest_sessionstart(session):
    # The module under test is the build tree's, not an installed copy.
    built = env_path("TG_PY_BUILD").resolve()
    got = pathlib.Path(transgesture.__file__).resolve().parent
    assert got == built, f"imported transgesture from {got}, expected {built}"


@pytest.fixture(scope="session")
def model(tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "model.safetensors"
    subprocess.run([str(env_path("TG_MAKE_MODEL")), str(out)], check=True)
    return out


@pytest.fixture(scope="session")
def wav():
    return env_path("TG_WAV")


@pytest.fixture(scope="session")
def cli():
    return env_path("TG_CLI")


@pytest.fixture(scope="session")
def gen(model):
    return transgesture.Generator.load(model)
