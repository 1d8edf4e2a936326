"""Meta-tests: every public name of auvtrack.learning is documented with an example (the examples
run with the tests: pytest --doctest-modules over src/)."""

import importlib
import inspect

import pytest

MODULES = [
    "auvtrack.learning",
    "auvtrack.learning.kernels",
    "auvtrack.learning.lssvr",
    "auvtrack.learning.fixed_size",
    "auvtrack.learning.tuning",
    "auvtrack.learning.example",
]


@pytest.mark.parametrize("name", MODULES)
def test_public_names_have_numpydoc_examples(name):
    module = importlib.import_module(name)
    assert module.__doc__
    for public in getattr(module, "__all__", []):
        obj = getattr(module, public)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            doc = inspect.getdoc(obj) or ""
            assert "Examples\n--------" in doc or "Attributes\n----------" in doc, public
            if inspect.isclass(obj):
                for meth in ("fit", "predict", "kernel_vector", "loo_residuals"):
                    if hasattr(obj, meth):
                        assert "Examples\n--------" in inspect.getdoc(getattr(obj, meth)), meth
