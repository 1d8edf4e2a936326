"""The docstring examples of the path modules run, and their public objects have one."""

from __future__ import annotations

import doctest
import importlib
import inspect

import pytest

MODULES = ("auvtrack.guidance.paths", "auvtrack.guidance.trajectory",
           "auvtrack.guidance.outer_loop", "auvtrack.scenarios.trajectory",
           "auvtrack.analysis.metrics")


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS, verbose=False)
    assert result.failed == 0 and result.attempted > 0


@pytest.mark.parametrize("name", ("auvtrack.guidance.paths", "auvtrack.scenarios.trajectory"))
def test_public_objects_have_examples(name):
    module = importlib.import_module(name)
    for attr, obj in vars(module).items():
        if attr.startswith("_") or getattr(obj, "__module__", None) != name:
            continue
        if inspect.isfunction(obj) or inspect.isclass(obj):
            assert "Examples" in (obj.__doc__ or ""), f"{name}.{attr} has no example"
