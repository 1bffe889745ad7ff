"""Bundled data by name (``lqgame solve zhang_case1``, ``lqgame hinf he1``), ``systems``, ``export``."""

import io
import json

import pytest

from lqgame import cli, examples, systems
from lqgame.cli.bundled import levels_table
from lqgame.hinf import optimal_level
from lqgame.hinf.standing import D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER, standing_assumptions


def run(argv, stdin_text=""):
    out, err = io.StringIO(), io.StringIO()
    code = cli.main(list(argv), stdin=io.StringIO(stdin_text), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_solve_and_check_take_a_bundled_game_by_name():
    code, out, err = run(["solve", "zhang_case1", "--json"])
    by_file = run(["solve", str(examples.__path__[0]) + "/zhang_case1.json", "--json"])[1]
    assert code == 0 and err == "" and json.loads(out)["X"] == json.loads(by_file)["X"]
    assert run(["check", "zhang_case2"])[0] == 0


def test_hinf_takes_a_bundled_system_by_name():
    code, out, err = run(["hinf", "he1", "--json"])
    data = json.loads(out)
    assert code == 0 and err == ""
    assert (data["gamma_lo"], data["gamma_hi"]) == optimal_level(systems.load("he1")).bracket


def test_a_bracket_left_wider_than_rtol_is_said_and_exits_1():
    """ac3's output-feedback bracket ends at a band rounding cannot resolve: the summary says so under the
    bracket, the JSON has the bracket's verdict beside the design's, and the exit code is 1 (not converged)
    although the design at 1.1 gamma_hi is certified."""
    code, out, err = run(["hinf", "ac3", "--output-feedback"])
    assert code == 1 and out.splitlines()[1].startswith("  the bracket is wider than rtol: ")
    assert err.startswith("lqgame hinf: not converged: the gamma* bracket: ") and "stops resolving" in err
    data = json.loads(run(["hinf", "ac3", "--output-feedback", "--json"])[1])
    assert data["bracket_converged"] is False and data["converged"] is False
    assert data["reason"] == f"the gamma* bracket: {data['bracket_reason']}" and data["unresolved"]
    code, out, _ = run(["hinf", "he1", "--json"])
    data = json.loads(out)
    assert code == 0 and data["bracket_converged"] and data["converged"]


def test_a_wrong_kind_of_name_or_an_unknown_one_says_what_exists():
    code, _, err = run(["solve", "he1"])
    assert code == 2 and "he1: a bundled system (a plant), not a game: lqgame hinf he1" in err
    code, _, err = run(["hinf", "zhang_case1"])
    assert code == 2 and "zhang_case1: a bundled game, not a plant: lqgame solve zhang_case1" in err
    code, _, err = run(["hinf", "he99"])
    assert code == 2 and "he99: no such file, nor a bundled system" in err and "cbm" in err
    code, _, err = run(["solve", "missing/zhang.json"])  # a path is a path: the file's own error
    assert code == 2 and "cannot read game file" in err


def test_a_file_of_a_bundled_name_wins(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scalar").write_text("{}", encoding="utf-8")
    code, _, err = run(["solve", "scalar"])
    assert code == 2 and "scalar: game: missing required key(s)" in err


def test_export_round_trips_a_system_and_a_game(tmp_path):
    code, text, err = run(["export", "he4"])
    assert code == 0 and err == "" and json.loads(text)["name"] == "he4"
    path = tmp_path / "he4.json"
    assert run(["export", "he4", str(path)])[0] == 0 and path.read_text(encoding="utf-8") == text
    by_file, by_name = run(["hinf", str(path), "--json"]), run(["hinf", "he4", "--json"])
    assert by_file[0] == 0 and json.loads(by_file[1]) == json.loads(by_name[1])  # bit for bit
    game = tmp_path / "z.json"
    assert run(["export", "zhang_case1", str(game)])[0] == 0
    assert (
        json.loads(run(["solve", str(game), "--json"])[1])["X"]
        == json.loads(run(["solve", "zhang_case1", "--json"])[1])["X"]
    )


def test_export_refuses_an_existing_file_a_directory_and_a_missing_folder(tmp_path):
    path = tmp_path / "g.json"
    path.write_text("keep", encoding="utf-8")
    code, _, err = run(["export", "scalar", str(path)])
    assert code == 2 and "exists; give --force" in err and path.read_text(encoding="utf-8") == "keep"
    assert run(["export", "scalar", str(path), "--force"])[0] == 0 and json.loads(path.read_text())["A"]
    code, _, err = run(["export", "scalar", str(tmp_path)])
    assert code == 2 and "is a directory" in err
    code, _, err = run(["export", "scalar", str(tmp_path / "no" / "g.json")])
    assert (
        code == 2 and "does not exist (lqgame creates no folders)" in err and not (tmp_path / "no").exists()
    )
    code, _, err = run(["export", "nonesuch"])
    assert code == 2 and "no bundled system or game 'nonesuch'" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]  # no temporary left


def test_systems_lists_every_system_and_game():
    code, out, err = run(["systems", "--json"])
    data = json.loads(out)
    assert code == 0 and err == ""
    assert [r["name"] for r in data["systems"]] == list(systems.names())
    assert [g["name"] for g in data["games"]] == list(examples.names())
    he4 = next(r for r in data["systems"] if r["name"] == "he4")
    assert (he4["n"], he4["m_w"], he4["m_u"], he4["p"], he4["p_y"]) == (8, 3, 4, 4, 2)
    assert he4["state"]["holds"] and he4["output"]["holds"]
    text = run(["systems"])[1]
    assert "37 bundled systems" in text and "6 example games" in text and "\n  he1 " in text
    rows = data["systems"]
    wide = {r["name"] for r in rows for k in ("state", "output") if not r[k].get("converged", True)}
    for line in text.splitlines()[2:39]:  # a bracket wider than rtol is marked, the others are not
        assert (" * " in line) == (line.split()[0] in wide), line
    assert ("\n  * the bracket ends at a band" in text) == bool(wide)


def _verdicts(name):
    failures = [n for n, _ in standing_assumptions(systems.load(name), information="output").failures]
    control = [n for n in failures if n not in (D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER)]
    return control, failures


@pytest.mark.parametrize("name", systems.names())
def test_the_committed_table_holds_the_computed_verdicts(name):
    row = levels_table()["systems"][name]
    plant = systems.load(name)
    assert (row["n"], row["m_w"], row["m_u"], row["p"], row["p_y"]) == (
        plant.n, plant.m_w, plant.m_u, plant.p, plant.p_y
    )  # fmt: skip
    control, every = _verdicts(name)
    assert (row["state"]["fails"], row["output"]["fails"]) == (control, every)
    for side in ("state", "output"):
        assert ("gamma_lo" in row[side]) == row[side]["holds"]


#: the systems whose searches take under a second or so here; the others (up to n = 480) are the
#: tool's to recompute (tools/systems_levels.py)
SMALL = [n for n, r in levels_table()["systems"].items() if r["n"] <= 20]


@pytest.mark.parametrize("name", SMALL)
def test_the_committed_brackets_hold_the_recomputed_gamma_star(name):
    """Both brackets are certified to hold gamma*, so they intersect, whatever the machine's rounding."""
    row = levels_table()["systems"][name]
    for side in ("state", "output"):
        if not row[side]["holds"]:
            continue
        opt = optimal_level(systems.load(name), information=side, rtol=levels_table()["rtol"])
        assert max(opt.gamma_lo, row[side]["gamma_lo"]) <= min(opt.gamma_hi, row[side]["gamma_hi"])
