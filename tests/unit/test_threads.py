"""lqgame.threads: the BLAS thread policy of the solvers (the measurements are ``make bench``'s)."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

import lqgame
import lqgame.threads as threads
from lqgame.errors import InvalidOptionError


@pytest.fixture
def policy():
    """Restore the policy and the limiter after a test."""
    saved = (threads._policy, threads._limiter)
    yield
    threads._policy, threads._limiter = saved


def test_the_policy_by_size_and_its_settings(policy):
    threads.set_blas_threads("auto")
    lo, hi = threads.AUTO_MIN_N, threads.AUTO_MAX_N
    assert threads.threads_for(lo) == threads.threads_for(hi) == threads.AUTO_THREADS == 1
    assert threads.threads_for(hi + 1) is None  # beyond the sizes measured: left alone
    assert threads.threads_for(lo - 1) is None and threads.threads_for(10) is None  # one thread anyway
    threads.set_blas_threads(3)
    assert threads.threads_for(10) == threads.threads_for(5000) == 3
    for off in (None, "off", "OFF"):
        threads.set_blas_threads(off)
        assert threads.threads_for(10) is None
    threads.set_blas_threads("2")  # as the environment variable gives it
    assert threads.threads_for(10) == 2
    for bad in (0, -1, 1.5, True, "two", [1]):
        with pytest.raises(InvalidOptionError, match="blas threads"):
            threads.set_blas_threads(bad)


def test_the_limit_holds_in_the_outermost_block_only(policy):
    calls = []

    @contextlib.contextmanager
    def limiter(k):
        calls.append(("enter", k))
        try:
            yield
        finally:
            calls.append(("exit", k))

    threads.install(limiter)
    threads.set_blas_threads("auto")
    with threads.blas_threads(100):
        with threads.blas_threads(100):
            pass
    assert calls == [("enter", 1), ("exit", 1)]
    calls.clear()
    with threads.blas_threads(10_000):  # beyond AUTO_MAX_N: no limit
        pass
    with threads.blas_threads(10):  # below AUTO_MIN_N: no limit
        pass
    threads.set_blas_threads(None)
    with threads.blas_threads(10):
        pass
    assert calls == []
    threads.set_blas_threads("auto")
    with pytest.raises(RuntimeError), threads.blas_threads(100):
        raise RuntimeError("the block's error passes, the limit is lifted")
    assert calls == [("enter", 1), ("exit", 1)] and threads._local.depth == 0


def test_solve_runs_with_one_blas_thread_and_restores_the_count(policy):
    threadpoolctl = pytest.importorskip("threadpoolctl")
    assert threads._limiter is not None  # import lqgame installed threadpoolctl's
    threads.set_blas_threads("auto")
    game = lqgame.random_game(1, 64, 3, 2, assumption="nash")  # n = AUTO_MIN_N; L_0 = 0 admissible
    seen = []

    def callback(it):
        seen.append(
            {lib["num_threads"] for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"}
        )

    with threadpoolctl.threadpool_limits(limits=2, user_api="blas"):
        before = {lib["num_threads"] for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"}
        r = lqgame.solve(game, callback=callback)
        after = {lib["num_threads"] for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"}
    assert r.converged and seen and all(s == {1} for s in seen)
    assert after == before
    threads.set_blas_threads(None)
    assert np.array_equal(lqgame.solve(game).X, r.X)  # the answer does not depend on the policy here
