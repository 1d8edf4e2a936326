"""Optional dependencies: one clear error naming the extra to install when one is missing."""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["MissingExtraError", "require"]


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message names the extra that provides it.

    The command line reports it as one ``error:`` line with exit status 2.

    Examples
    --------
    >>> print(MissingExtraError("dask", "distributed", "--executor dask"))  # doctest: +ELLIPSIS
    the optional dependency distributed is missing (needed for --executor dask); ...auvtrack[dask]"
    """

    def __init__(self, extra: str, module: str, purpose: str):
        self.extra, self.module_name, self.purpose = extra, module, purpose
        super().__init__(f"the optional dependency {module} is missing (needed for {purpose}); "
                         f'install it with: pip install "auvtrack[{extra}]"')


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingExtraError` naming ``extra``.

    Parameters
    ----------
    module : str
        The module to import, e.g. ``"distributed"``.
    extra : str
        The package extra that installs it, e.g. ``"dask"``.
    purpose : str
        What needs it, for the message, e.g. ``"--executor dask"``.

    Returns
    -------
    module
        The imported module.

    Examples
    --------
    >>> require("json", "none", "an example").__name__
    'json'
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        # only the module itself (or its own dependencies) missing counts; a bug inside it does not
        raise MissingExtraError(extra, module, purpose) from exc
