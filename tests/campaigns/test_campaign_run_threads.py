"""A campaign run holds every thread pool to one thread (the same rounding in every executor),
with the libraries' inspection kept between runs and redone once a module has been imported."""

from __future__ import annotations

import sys

from threadpoolctl import ThreadpoolController, threadpool_info

from auvtrack.campaigns import runner


def _threads() -> list[int]:
    return [i["num_threads"] for i in threadpool_info()]


def test_one_thread_inside_and_restored_after(monkeypatch):
    import scipy.linalg  # noqa: F401 - its BLAS loaded: at least one pool to limit

    monkeypatch.setattr(runner, "_limiter", None)
    before = _threads()
    for _ in range(2):  # made, then kept
        with runner._one_thread():
            assert _threads() and set(_threads()) == {1}
        assert _threads() == before
    assert runner._limiter is not None and runner._limiter[0] == len(sys.modules)


def test_the_inspection_is_redone_after_an_import(monkeypatch):
    outside = set(_threads())
    empty = ThreadpoolController().select(internal_api="none-such")
    monkeypatch.setattr(runner, "_limiter", (len(sys.modules), empty))
    with runner._one_thread():  # kept: this stale controller limits nothing
        kept = set(_threads())
    if outside != {1}:  # (on one core every pool has one thread anyway)
        assert kept == outside
    monkeypatch.setattr(runner, "_limiter", (len(sys.modules) - 1, empty))  # "an import since"
    with runner._one_thread():
        assert set(_threads()) == {1}
    assert runner._limiter[1] is not empty
