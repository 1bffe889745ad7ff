"""Every input checked before use, in lqgame's own error types (issue 23, the library half of item 5).

- Booleans and non-numbers inside numeric matrices are refused by name, with the entry and its index,
  from Python (:class:`lqgame.InvalidGameError`) and from the command line (exit 2), in games and plants.
- The public kernels check the shapes of their arguments against the game and raise
  :class:`lqgame.InvalidOptionError` naming the argument, what was expected and what was found, where
  numpy would raise its own matmul error or compute with a wrong matrix.
- A plant's name must be a string.
"""

import inspect
import io
import json

import numpy as np
import pytest

import lqgame
from lqgame import cli, examples, policy, riccati
from lqgame.hinf import Plant, synthesize

GAME = dict(
    A=[[0.5, 0.0], [0.0, 0.5]], B1=[[1.0], [1.0]], B2=[[1.0], [0.0]], Q=[[1, 0], [0, 1]], R1=[[1]], R2=[[4]]
)
PLANT = dict(
    A=[[0.5, 0.1], [0.0, 0.5]], Bw=[[1.0], [0.0]], Bu=[[0.0], [1.0]], C1=[[1, 0], [0, 0]], D12=[[0], [1]]
)


def run(argv, stdin_text=""):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=io.StringIO(stdin_text), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    "entry, found",
    [(True, "True (a boolean)"), (False, "False (a boolean)"), ("0.5", "'0.5' (a string)"), (None, "None")],
)
def test_a_non_number_in_a_game_matrix_is_refused_by_name(entry, found):
    A = [[0.5, entry], [0.0, 0.5]]
    with pytest.raises(
        lqgame.InvalidGameError, match=r"^A: expected a 2-D array of real numbers; found"
    ) as exc:
        lqgame.LQGame(**{**GAME, "A": A})
    if isinstance(entry, bool):  # numpy alone would read it as 1.0 or 0.0
        assert str(exc.value).endswith(f"found {found} at index (0, 1)")
    code, out, err = run(["solve", "-", "--json"], json.dumps({**GAME, "A": A}))
    assert code == 2 and json.loads(out)["error"]["kind"] == "invalid-input", err
    assert "A: expected a 2-D array of real numbers" in json.loads(out)["error"]["message"]
    assert "Traceback" not in err


def test_the_same_game_with_numbers_solves():
    """The refusal above is of the boolean, not of the game: with 1.0 in its place it solves."""
    game = lqgame.LQGame(**{**GAME, "A": [[0.5, 1.0], [0.0, 0.5]]})
    assert lqgame.solve(game).converged


@pytest.mark.parametrize("key", ["A", "Bw", "Bu", "C1", "D12"])
def test_a_boolean_in_a_plant_matrix_is_refused_by_name(key):
    M = [list(row) for row in PLANT[key]]
    M[0][0] = True
    with pytest.raises(
        lqgame.InvalidGameError, match=rf"^{key}: .*found True \(a boolean\) at index \(0, 0\)"
    ):
        Plant(**{**PLANT, key: M})
    code, _, err = run(["hinf", "-"], json.dumps({**PLANT, key: M}))
    assert code == 2 and f"{key}: expected a 2-D array of real numbers" in err and "Traceback" not in err


@pytest.mark.parametrize("name", [5, True, ["he1"]])
def test_a_plant_name_that_is_not_a_string(name):
    with pytest.raises(lqgame.InvalidOptionError, match="name: expected a string; found"):
        Plant(**PLANT, name=name)
    code, _, err = run(["hinf", "-"], json.dumps({**PLANT, "name": name}))
    assert code == 2 and "name: expected a string" in err


# ------------------------------------------------------------------ the kernels' shapes
#: the Riccati kernels that take a policy or a value matrix
RICCATI_KERNELS = ("follower_riccati_map", "best_response_gain", "solve_follower_riccati", "gare_residual")


def _kernels():
    """Each public kernel of lqgame.policy and lqgame.riccati with the arguments of a valid call."""
    game = examples.load("zhang_case1")
    star = lqgame.solve_gare(game)
    K, L, X, Y = star.K, star.L, star.X, star.Y
    values = {"game": game, "K": K, "L": L, "X": X, "Y": Y}
    out = []
    for module, name in [(policy, n) for n in policy.__all__] + [(riccati, n) for n in RICCATI_KERNELS]:
        f = getattr(module, name)
        if not callable(f) or name in ("as_policy", "curvature"):
            continue
        params = [p for p in inspect.signature(f).parameters.values() if p.kind is p.POSITIONAL_OR_KEYWORD]
        out.append((name, f, {p.name: values[p.name] for p in params}))
    return out


KERNELS = _kernels()


@pytest.mark.parametrize("name, f, args", KERNELS, ids=[k[0] for k in KERNELS])
def test_every_kernel_checks_each_argument_against_the_game(name, f, args):
    f(**args)  # the valid call works
    for arg, value in args.items():
        if arg == "game":
            with pytest.raises(lqgame.InvalidOptionError, match="game: expected an LQGame; found dict"):
                f(**{**args, "game": GAME})
            continue
        rows, cols = value.shape
        wrong = np.zeros((rows + 1, cols))
        with pytest.raises(
            lqgame.InvalidOptionError,
            match=rf"^{arg}: expected .* of shape \({rows}, {cols}\); found shape \({rows + 1}, {cols}\)$",
        ):
            f(**{**args, arg: wrong})
        boolean = value.tolist()
        boolean[0][0] = True
        with pytest.raises(lqgame.InvalidOptionError, match=rf"^{arg}: .*found True \(a boolean\) at index"):
            f(**{**args, arg: boolean})
        nan = np.array(value, dtype=float)
        nan[0, 0] = np.nan
        with pytest.raises(lqgame.InvalidOptionError, match=rf"^{arg}: expected finite entries"):
            f(**{**args, arg: nan})


def test_cost_of_a_wrong_shape_says_which_and_why():
    game = examples.load("zhang_case1")
    with pytest.raises(lqgame.InvalidOptionError) as exc:
        lqgame.cost(game, np.zeros((2, game.n)), np.zeros((game.m2, game.n)))
    assert (
        str(exc.value) == f"K: expected player 1's policy K of shape (1, {game.n}); found shape (2, {game.n})"
    )


def test_best_response_and_a_design_start_refuse_booleans():
    game = examples.load("scalar")
    with pytest.raises(lqgame.InvalidOptionError, match=r"^policy: .*found True \(a boolean\)"):
        lqgame.best_response(game, [[True]])
    with pytest.raises(lqgame.InvalidOptionError, match=r"^warm_start: .*found True \(a boolean\)"):
        lqgame.best_response(game, [[0.0]], method="quasi-newton", warm_start=[[True]])
    with pytest.raises(lqgame.InvalidOptionError, match=r"^init: .*found True \(a boolean\)"):
        lqgame.solve(game, init=[[True]])
    plant = Plant(**PLANT)
    with pytest.raises(lqgame.InvalidOptionError, match=r"^init: .*found True \(a boolean\)"):
        synthesize(plant, 10.0, method="quasi-newton", init=[[True, 0.0]])
