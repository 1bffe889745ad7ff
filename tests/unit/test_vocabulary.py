"""One vocabulary and named sign conventions (issue 23, items 3 and 4).

- What the command line's JSON reports about a run, a :class:`lqgame.Result` carries under the same
  name; the bracket's keys are :class:`lqgame.hinf.OptimalLevel`'s fields.
- The kernels of :mod:`lqgame.policy` take their arguments in one order (game, policies, value and
  state matrices) and their options by keyword.
- The old names are gone (no shims).
- Every result names its sign convention in its repr, every JSON output in a ``"convention"`` key, and
  the gain in the other convention is offered under a name that says which, and is that gain: the
  H-infinity controller of a plant is ``K_hinf`` of the game's result on the plant's game.
"""

import dataclasses
import inspect
import io
import json
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import lqgame
from lqgame import cli, examples, policy, riccati, systems
from lqgame.game import GAME_CONVENTION
from lqgame.hinf import OptimalLevel, optimal_level, synthesize
from lqgame.hinf.plant import HINF_CONVENTION
from lqgame.interop.quantecon.breakdown import BreakdownTheta

EXAMPLE = str(resources.files("lqgame.examples") / "zhang_case1.json")


def run(argv, stdin_text=""):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=io.StringIO(stdin_text), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def _plant_file(name: str) -> str:
    p = systems.load(name)
    return json.dumps({k: np.asarray(getattr(p, k)).tolist() for k in ("A", "Bw", "Bu", "C1", "D12")})


def test_a_result_carries_what_the_solve_json_reports():
    code, out, err = run(["solve", EXAMPLE, "--json", "--init", "auto"])
    assert code == 0, err
    payload = json.loads(out)
    result = lqgame.solve(examples.load("zhang_case1"), init="auto")
    for key in set(payload) - {"game", "warnings", "history", "report"}:
        assert hasattr(result, key), key
        mine = getattr(result, key)
        if isinstance(mine, (str, bool, int)):
            assert payload[key] == mine, key
    assert result.init == "auto" and payload["spectral_radius"] == result.spectral_radius
    assert payload["distance_to_gare"] == result.distance_to_gare
    assert result.distance_to_gare["X"] < 1e-8


def test_result_init_says_how_the_start_was_given():
    game = examples.load("scalar")
    assert lqgame.solve(game).init == "zero"
    assert lqgame.solve(game, init=[[0.1]]).init == "array"
    assert lqgame.solve(game, check=False).distance_to_gare is None


def test_the_bracket_json_keys_are_the_bracket_fields():
    code, out, err = run(["hinf", "-", "--json"], _plant_file("toy"))
    assert code == 0, err
    payload = json.loads(out)
    fields = {f.name for f in dataclasses.fields(OptimalLevel)}
    for key in ("gamma_lo", "gamma_hi", "lo_reason", "bracket_tests", "rtol", "information", "unresolved"):
        assert key in payload and key in fields, key
    opt = optimal_level(systems.load("toy"), rtol=payload["rtol"])
    assert payload["bracket_tests"] == opt.bracket_tests == len(opt.levels_tested)


def test_the_old_names_are_gone():
    assert "step" not in inspect.signature(lqgame.best_response).parameters
    assert "step_rule" in inspect.signature(lqgame.best_response).parameters
    assert "follower_step" not in inspect.signature(lqgame.solve).parameters
    assert "follower_step_rule" in inspect.signature(lqgame.solve).parameters
    for cls, gone in ((OptimalLevel, {"tests", "levels"}), (BreakdownTheta, {"tests", "thetas"})):
        names = {f.name for f in dataclasses.fields(cls)}
        assert not names & gone and "bracket_tests" in names, cls
    with pytest.raises(TypeError):
        lqgame.best_response(examples.load("scalar"), [[0.0]], method="gradient", step="theory")


#: the order of a kernel's positional arguments: each kernel's are a subsequence of this
ARGUMENT_ORDER = ("game", "K", "L", "X", "Y")


KERNELS = [
    (policy, n) for n in policy.__all__ if n not in ("as_policy", "curvature", "HESSIAN_MAX_ENTRIES")
] + [
    (riccati, n)
    for n in ("follower_riccati_map", "best_response_gain", "solve_follower_riccati", "gare_residual")
]


@pytest.mark.parametrize("module, name", KERNELS, ids=[n for _, n in KERNELS])
def test_the_kernels_share_one_argument_order(module, name):
    params = inspect.signature(getattr(module, name)).parameters.values()
    positional = [p.name for p in params if p.kind is p.POSITIONAL_OR_KEYWORD]
    assert positional[0] == "game"
    assert all(p in ARGUMENT_ORDER for p in positional), positional
    assert positional == sorted(positional, key=ARGUMENT_ORDER.index)
    # options (leader=) come by keyword: O_matrix(game, X, "L") would read as a policy L
    assert all(p.kind is p.KEYWORD_ONLY for p in params if p.name not in ARGUMENT_ORDER)


def test_O_matrix_refuses_a_leader_in_the_place_of_a_policy():
    game = examples.load("scalar")
    X = lqgame.solve_gare(game).X
    with pytest.raises(TypeError):
        lqgame.O_matrix(game, X, "L")
    with pytest.raises(lqgame.InvalidOptionError, match="leader: expected 'L' or 'K'; found 'M'"):
        lqgame.O_matrix(game, X, leader="M")


def test_every_result_names_its_convention():
    game = examples.load("zhang_case1")
    result = lqgame.solve(game)
    star = lqgame.solve_gare(game)
    response = lqgame.best_response(game, star.L)
    follower = lqgame.solve_follower_riccati(game, star.L)
    for r in (result, star, response, follower):
        assert r.convention == GAME_CONVENTION and GAME_CONVENTION in repr(r) and "\n" not in repr(r)
    plant = systems.load("toy")
    opt = optimal_level(plant)
    design = synthesize(plant, 1.2 * opt.gamma_hi, method="quasi-newton", bracket=opt)
    for r in (opt, opt.hi_test, design, design.sweep):
        assert r.convention == HINF_CONVENTION and HINF_CONVENTION in repr(r) and "\n" not in repr(r)


@pytest.mark.parametrize(
    "argv, stdin, convention",
    [
        (["solve", EXAMPLE, "--json"], "", GAME_CONVENTION),
        (["check", EXAMPLE, "--json"], "", GAME_CONVENTION),
        (["hinf", "-", "--json"], "toy", HINF_CONVENTION),
    ],
)
def test_every_json_output_names_its_convention(argv, stdin, convention):
    code, out, err = run(argv, _plant_file(stdin) if stdin else "")
    assert code == 0, err
    assert json.loads(out)["convention"] == convention
    code, out, err = run([a for a in argv if a != "--json"], _plant_file(stdin) if stdin else "")
    assert f"convention: {convention}" in out


def test_the_gain_in_the_other_convention_is_that_gain():
    """The design's K is K_hinf of the game's solutions at that level, and K_game their K."""
    plant = systems.load("toy")
    gamma = 1.2 * optimal_level(plant).gamma_hi
    design = synthesize(plant, gamma)
    game = plant.game(gamma)
    star = lqgame.solve_gare(game)
    result = lqgame.solve(game, leader="K", init="auto")
    scale = np.linalg.norm(design.K)
    assert np.linalg.norm(star.K_hinf - design.K) <= 1e-8 * scale
    assert np.linalg.norm(result.K_hinf - design.K) <= 1e-8 * scale
    assert np.array_equal(design.K_game, -design.K) and np.array_equal(result.K_hinf, -result.K)
    # the same closed loop in both conventions: A + Bu u with u = -K x, and A - B1 u1 with u1 = K_game x
    assert np.allclose(plant.A - plant.Bu @ design.K, game.A - game.B1 @ design.K_game, rtol=0, atol=0)


# ------------------------------------------------------------------ the vocabulary page
PAGE = Path(__file__).resolve().parents[2] / "docs" / "vocabulary.md"


def _table_rows() -> list[list[str]]:
    text = PAGE.read_text(encoding="utf-8")
    rows = [line.strip("|").split(" | ") for line in text.splitlines() if line.startswith("| ")]
    return [r for r in rows if r[0] != "concept"]


def _items(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def _python_name(item: str) -> None:
    """Fail unless ``item`` (``Name``, ``Name()``, ``Name.attr``, ``name(arg=, ...)``) names what exists."""
    spaces = (lqgame, lqgame.hinf, lqgame.interop.quantecon)
    head, _, call = item.partition("(")
    owner, _, attr = head.partition(".")
    obj = next((getattr(s, owner) for s in spaces if hasattr(s, owner)), None)
    assert obj is not None, f"{item}: no {owner} in lqgame, lqgame.hinf or lqgame.interop.quantecon"
    if attr:
        names = {f.name for f in dataclasses.fields(obj)} if dataclasses.is_dataclass(obj) else set()
        assert attr in names or hasattr(obj, attr), f"{item}: {owner} has no {attr}"
    args = [a.strip().rstrip("=") for a in call.rstrip(")").split(",") if a.strip()]
    params = inspect.signature(obj).parameters if args else {}
    assert all(a in params for a in args), f"{item}: {owner} takes no {set(args) - set(params)}"


def _json_keys(obj) -> set[str]:
    if isinstance(obj, dict):
        return set(obj) | {k for v in obj.values() for k in _json_keys(v)}
    if isinstance(obj, list):
        return {k for v in obj for k in _json_keys(v)}
    return set()


def _every_json_key() -> set[str]:
    keys = set()
    for argv, stdin in (
        (["solve", EXAMPLE, "--json"], ""),
        (["check", EXAMPLE, "--json"], ""),
        (["hinf", "-", "--json", "--method", "quasi-newton"], _plant_file("toy")),
    ):
        code, out, err = run(argv, stdin)
        assert code == 0, err
        keys |= _json_keys(json.loads(out))
    return keys


def _flags() -> set[str]:
    parser = cli.build_parser()
    subs = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return {s for sub in subs for p in sub.choices.values() for a in p._actions for s in a.option_strings}


def test_the_vocabulary_table_names_what_exists():
    rows = _table_rows()
    assert len(rows) >= 40
    keys, flags = _every_json_key(), _flags()
    for concept, python, in_json, command in rows:
        for item in _items(python):
            _python_name(item)
        for item in _items(in_json):
            if item.startswith('"'):
                assert item.strip('"') in keys, f"{concept}: no JSON key {item}"
        for item in _items(command):
            if item.startswith("--"):
                assert item.split()[0] in flags, f"{concept}: no flag {item}"


def test_the_table_check_finds_a_wrong_name():
    with pytest.raises(AssertionError, match="OptimalLevel has no tests"):
        _python_name("OptimalLevel.tests")
    with pytest.raises(AssertionError, match="takes no"):
        _python_name("best_response(step=)")


def test_the_conventions_table_names_each_convention_as_the_results_do():
    page = (PAGE.parent / "conventions.md").read_text(encoding="utf-8")
    table = [line for line in page.splitlines() if line.startswith("|")]
    assert len([line for line in table if line.startswith("|---")]) == 1  # one table
    named = next(line for line in table if line.startswith("| named in every result |"))
    assert f"`{GAME_CONVENTION}`" in named and f"`{HINF_CONVENTION}`" in named
    other = next(line for line in table if line.startswith("| the other convention's gain |"))
    assert "`K_game`" in other and "`K_hinf`" in other
