"""``benchmarks/side_by_side.py``: two checkouts timed in alternating order by pinned workers.

What is tested is the method, not a speed: each worker imports its own checkout's code, both solve the
same games, the order alternates round by round, and the summary keeps the games both solved, apart
from those where the iteration counts differ. No timing is asserted.
"""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import pytest

from benchmarks import side_by_side as sbs

ROOT = Path(sbs.ROOT)


def _rec(before, after, its=(3, 3)):
    return {
        "reps": 1,
        "before": [{"cpu": t, "iterations": its[0]} for t in before],
        "after": [{"cpu": t, "iterations": its[1]} for t in after],
    }


def test_summary_keeps_the_games_both_solved_and_sets_apart_unequal_iterations():
    results = {"default": {"a": _rec([1.0, 1.0], [0.5, 0.5]), "b": _rec([1.0], [2.0], its=(3, 4)), "c": None}}
    s = sbs.summary(results)["default"]
    assert s["all"]["games"] == 2 and s["same_iterations"]["games"] == 1
    assert s["same_iterations"]["median"] == 0.5
    assert s["all"]["geometric_mean"] == pytest.approx(math.sqrt(0.5 * 2.0))


def test_a_checkout_against_itself(tmp_path):
    """Both workers run this checkout's code on the same matrices; the rounds alternate the order."""
    games = sbs.benchmark_games(max_n=4)
    assert games and all(fields["A"].shape[0] <= 4 for _, fields in games)
    path = tmp_path / "games.pkl"
    path.write_bytes(pickle.dumps(games[:1]))
    before, after = (sbs.Worker(ROOT, str(path), cpu=min(sbs.os.sched_getaffinity(0))) for _ in range(2))
    try:
        assert Path(before.package) == ROOT / "lqgame"
        name = games[0][0]
        rec = sbs.compare(before, after, "qn-exact", name, rounds=2, target=0.001)
        assert len(rec["before"]) == len(rec["after"]) == 2
        assert rec["before"][0]["iterations"] == rec["after"][0]["iterations"] > 0
        assert "error" in before.measure("qn-exact", "no-such-game", 1)  # a failure is an answer, not a crash
    finally:
        before.close()
        after.close()


def test_unknown_configurations_and_trees_are_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        sbs.main([str(ROOT), str(ROOT), "--configurations", "default,fastest"])
    assert "--configurations: unknown fastest" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        sbs.main([str(tmp_path), str(ROOT)])
    assert "is not a checkout of lqgame" in capsys.readouterr().err
