"""Meta-tests of the environment block: docstring examples run, public names documented."""

import doctest
import inspect

import pytest

import auvtrack.environment as env
from auvtrack.environment import current, sea_states, waves


@pytest.mark.parametrize("module", [current, waves, sea_states], ids=lambda m: m.__name__)
def test_docstring_examples_exist(module):
    # they run with the tests (pytest --doctest-modules over src/, see pyproject.toml)
    assert sum(len(t.examples) for t in doctest.DocTestFinder().find(module)) > 0


@pytest.mark.parametrize("name", env.__all__)
def test_every_public_name_is_documented(name):
    obj = getattr(env, name)
    if inspect.isfunction(obj) or inspect.isclass(obj):
        doc = inspect.getdoc(obj)
        assert doc, f"{name} has no docstring"
        if inspect.isfunction(obj) or name in {"CurrentParams", "WaveParams", "WaveField"}:
            assert "Examples" in doc, f"{name} has no example"


def test_all_lists_exactly_the_exports():
    assert sorted(env.__all__) == sorted(set(env.__all__))
    for name in env.__all__:
        assert hasattr(env, name)
