import os
import sys

# ``python -m auvtrack`` puts the working directory first on sys.path; auvtrack never imports
# from there (docs/trust.md): a stray module in the current folder must not shadow a library
# imported later (the package itself is already imported)
try:
    _cwd = os.getcwd()
except OSError:  # the working directory is gone
    _cwd = ""
if not sys.flags.safe_path and sys.path and sys.path[0] in ("", _cwd):
    del sys.path[0]

from auvtrack.cli import main  # noqa: E402

raise SystemExit(main())
