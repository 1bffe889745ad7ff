"""Bundled data by name: the example games and the benchmark systems, wherever a file goes.

``lqgame solve zhang_case1`` reads the bundled game ``zhang_case1`` (:mod:`lqgame.examples`) and
``lqgame hinf he1`` the bundled system ``he1`` sampled at 0.1 s (:mod:`lqgame.systems`). An
argument is a file when a file of that name exists (a file always wins), else a bundled name, else
an error that says which names exist. ``lqgame systems`` lists both collections from the committed
table ``lqgame/systems/data/levels.json`` (written by ``tools/systems_levels.py``: the searches of
gamma* take minutes on the large systems, too long for a listing), and ``lqgame export`` writes one
out as the JSON file the commands read.
"""

from __future__ import annotations

import functools
import json
import os
from importlib import resources

from .. import examples, systems
from ..assumption import assumption_report
from ..errors import InvalidGameError, InvalidOptionError
from ..game import LQGame
from ..hinf import Plant
from .output import matrix

__all__ = [
    "bundled_game", "bundled_plant", "kind_of", "levels_table", "plant_dict", "listing_json", "listing_text",
    "export_text", "run_systems",
]  # fmt: skip

#: the matrices of a plant file, in the order they are written
PLANT_MATRICES = ("A", "Bw", "Bu", "C1", "D12", "D11", "C2", "D21", "D22")


def kind_of(name: str) -> str | None:
    """``"game"`` for a bundled example game, ``"system"`` for a bundled system, ``None`` otherwise.

    Parameters
    ----------
    name : str
        A command-line argument.
    """
    if name in examples.names():
        return "game"
    if name in systems.names():
        return "system"
    return None


def _is_file(text: str) -> bool:
    """A path rather than a name: ``-``, an existing file, or text with a folder or a ``.json`` ending."""
    return text == "-" or os.path.exists(text) or os.sep in text or "/" in text or text.endswith(".json")


def _no_such(text: str, wanted: str, command: str) -> InvalidGameError:
    names = examples.names() if wanted == "game" else systems.names()
    return InvalidGameError(
        f"{text}: no such file, nor a bundled {wanted} of that name; the bundled {wanted}s are "
        f"{', '.join(names)} (lqgame systems lists them; {command} takes a file or one of them)"
    )


def bundled_game(text: str) -> LQGame | None:
    """The bundled game ``text`` when ``text`` names one and is not a file; ``None`` when it is a file.

    Parameters
    ----------
    text : str
        The ``GAME.json`` argument of ``solve`` or ``check``.

    Raises
    ------
    InvalidGameError
        ``text`` is neither a file nor a bundled game (a bundled system is named as such).
    """
    if _is_file(text):
        return None
    kind = kind_of(text)
    if kind == "game":
        return examples.load(text)
    if kind == "system":
        raise InvalidGameError(
            f"{text}: a bundled system (a plant), not a game: lqgame hinf {text} designs its H-infinity "
            f"controller; solve and check take a game file or one of {', '.join(examples.names())}"
        )
    raise _no_such(text, "game", "the command")


def bundled_plant(text: str) -> Plant | None:
    """The bundled system ``text`` at 0.1 s when ``text`` names one and is not a file; ``None`` for a file.

    Parameters
    ----------
    text : str
        The ``SYSTEM.json`` argument of ``hinf``.

    Raises
    ------
    InvalidGameError
        ``text`` is neither a file nor a bundled system (a bundled game is named as such).
    """
    if _is_file(text):
        return None
    kind = kind_of(text)
    if kind == "system":
        return systems.load(text)
    if kind == "game":
        raise InvalidGameError(
            f"{text}: a bundled game, not a plant: lqgame solve {text} solves it; hinf takes a plant file "
            "or a bundled system (lqgame systems lists them)"
        )
    raise _no_such(text, "system", "hinf")


def plant_dict(plant: Plant) -> dict:
    """``plant`` as the JSON object of a plant file (``lqgame hinf`` reads it back exactly).

    Parameters
    ----------
    plant : Plant
        A plant with ``dt`` set.
    """
    out = {k: matrix(getattr(plant, k)) for k in PLANT_MATRICES if getattr(plant, k) is not None}
    out.update(dt=plant.dt, name=plant.name, source=plant.source)
    return {k: v for k, v in out.items() if v is not None}


@functools.cache
def levels_table() -> dict:
    """The committed table of the systems: dimensions, standing assumptions, brackets of gamma*."""
    text = (resources.files(systems.__name__) / "data" / "levels.json").read_text(encoding="utf-8")
    return json.loads(text)


def _game_row(name: str) -> dict:
    game = examples.load(name)
    rep = assumption_report(game)
    return {
        "name": name, "n": game.n, "m1": game.m1, "m2": game.m2, "assumption_1": rep.holds,
        "leaders": list(rep.leaders), "discount": game.discount, "cross_terms": not game.is_standard,
    }  # fmt: skip


def listing_json() -> dict:
    """What ``lqgame systems --json`` prints: the systems (from the committed table) and the games."""
    table = levels_table()
    rows = [{"name": name, **row} for name, row in table["systems"].items()]
    missing = sorted(set(systems.names()) - set(table["systems"]))
    if missing:
        raise InvalidOptionError(f"the committed table of the systems lacks {', '.join(missing)}")
    return {
        "systems": rows,
        "dt": table["dt"],
        "rtol": table["rtol"],
        "games": [_game_row(name) for name in examples.names()],
    }


#: the mark of a bracket that ends at a band of unresolved levels, wider than the listing's rtol
WIDE = "*"


def _bracket(verdict: dict) -> str:
    if not verdict["holds"]:
        return "-"
    wide = "" if verdict["converged"] else f" {WIDE}"
    return f"{verdict['gamma_lo']:.6g} .. {verdict['gamma_hi']:.6g}{wide}"


def _verdict(verdict: dict) -> str:
    return "holds" if verdict["holds"] else "fails: " + "; ".join(verdict["fails"])


def listing_text(data: dict) -> str:
    """The summary of ``lqgame systems``: a table of the systems, then one of the example games.

    Parameters
    ----------
    data : dict
        :func:`listing_json`'s object.
    """
    lines = [
        f"{len(data['systems'])} bundled systems (COMPleib, sampled at dt = {data['dt']:g} s; "
        f"gamma* bracketed to rtol {data['rtol']:g}):",
        f"  {'name':<6} {'n':>4} {'m_w':>4} {'m_u':>4} {'p':>4} {'p_y':>4}  {'gamma* (state)':<22} "
        f"{'gamma* (output)':<22} standing assumptions (state; output)",
    ]
    for r in data["systems"]:
        lines.append(
            f"  {r['name']:<6} {r['n']:>4} {r['m_w']:>4} {r['m_u']:>4} {r['p']:>4} {r['p_y']:>4}  "
            f"{_bracket(r['state']):<22} {_bracket(r['output']):<22} "
            f"{_verdict(r['state'])}; {_verdict(r['output'])}"
        )
    if any(not r[k].get("converged", True) for r in data["systems"] for k in ("state", "output")):
        lines.append(
            f"  {WIDE} the bracket ends at a band of levels that rounding cannot resolve (wider than rtol; "
            "lqgame hinf NAME says why)"
        )
    lines += [
        f"{len(data['games'])} example games (lqgame solve NAME, lqgame check NAME):",
        f"  {'name':<28} {'n':>3} {'m1':>3} {'m2':>3}  Assumption 1, leaders",
    ]
    for g in data["games"]:
        leaders = ", ".join(g["leaders"]) or "none"
        verdict = "holds" if g["assumption_1"] else "fails"
        lines.append(f"  {g['name']:<28} {g['n']:>3} {g['m1']:>3} {g['m2']:>3}  {verdict}, leaders {leaders}")
    lines.append("lqgame export NAME [FILE] writes one out as the JSON file the commands read.")
    return "\n".join(lines)


def export_text(name: str) -> str:
    """The JSON file of the bundled system or game ``name``: a plant file or a game file.

    Parameters
    ----------
    name : str
        One of the names ``lqgame systems`` lists.

    Raises
    ------
    InvalidOptionError
        ``name`` is not bundled (the message gives the names).
    """
    kind = kind_of(name)
    if kind is None:
        raise InvalidOptionError(
            f"export: no bundled system or game {name!r}; the systems are {', '.join(systems.names())} and "
            f"the games {', '.join(examples.names())}"
        )
    obj = plant_dict(systems.load(name)) if kind == "system" else examples.load(name).to_dict()
    return json.dumps(obj, indent=1, allow_nan=False) + "\n"


def run_systems(args) -> tuple[int, dict, str]:
    """``lqgame systems``: the listing, as JSON and as a table.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    """
    data = listing_json()
    return 0, data, listing_text(data)
