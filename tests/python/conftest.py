import pathlib

import pytest

import rfppo

DATA = pathlib.Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="session")
def pyrenees() -> rfppo.Terrain:
    """The bundled default map (loaded once per session)."""
    return rfppo.Terrain.default()


@pytest.fixture(scope="session")
def data_dir() -> pathlib.Path:
    return DATA
