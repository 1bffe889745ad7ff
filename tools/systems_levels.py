"""Write ``lqgame/systems/data/levels.json``: what ``lqgame systems`` lists for each bundled system.

For every system of :mod:`lqgame.systems`, sampled at the default 0.1 s: its dimensions, the verdicts
of the standing assumptions of state feedback and of output feedback
(:func:`lqgame.hinf.standing.standing_assumptions`, with the names of those that fail), and, where
they hold, the certified bracket of the optimal level gamma* of each
(:func:`lqgame.hinf.optimal_level`, ``rtol = 1e-6``). The searches take minutes on the large
systems (cbm, cm4, cm5, iss), which is why the listing reads this file instead of running them.
``tests/unit/test_cli_systems.py`` checks the verdicts of every system and the brackets of the
small ones against a fresh computation. Run from the repository root::

    OPENBLAS_NUM_THREADS=1 .venv/bin/python tools/systems_levels.py           # rewrite the file
    OPENBLAS_NUM_THREADS=1 .venv/bin/python tools/systems_levels.py --only he1 toy  # update some rows
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

FILE = Path(__file__).resolve().parents[1] / "lqgame" / "systems" / "data" / "levels.json"
#: the relative width of each bracket
RTOL = 1e-6
INFORMATION = ("state", "output")


def verdicts(plant) -> dict:
    """``{"state": {...}, "output": {...}}``: whether each pattern's standing assumptions hold, which fail.

    Parameters
    ----------
    plant : lqgame.hinf.Plant
        A bundled system.
    """
    from lqgame.hinf.standing import D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER, standing_assumptions

    every = [name for name, _ in standing_assumptions(plant, information="output").failures]
    control = [name for name in every if name not in (D21_RANK, DETECTABLE, NO_CIRCLE_ZERO_FILTER)]
    return {"state": {"holds": not control, "fails": control}, "output": {"holds": not every, "fails": every}}


def row(name: str) -> dict:
    """The entry of one system: dimensions, verdicts and the brackets where the assumptions hold.

    Parameters
    ----------
    name : str
        One of :func:`lqgame.systems.names`.
    """
    from lqgame import systems
    from lqgame.hinf import optimal_level

    plant = systems.load(name)
    out = {"n": plant.n, "m_w": plant.m_w, "m_u": plant.m_u, "p": plant.p, "p_y": plant.p_y}
    for information, verdict in verdicts(plant).items():
        if verdict["holds"]:
            opt = optimal_level(plant, information=information, rtol=RTOL)
            verdict.update(gamma_lo=opt.gamma_lo, gamma_hi=opt.gamma_hi, converged=opt.converged)
        out[information] = verdict
    return out


def main(argv: list[str] | None = None) -> int:
    """Compute the rows (all, or ``--only`` some) and write the file.

    Parameters
    ----------
    argv : list of str, optional
        The command line (default ``sys.argv[1:]``).
    """
    from lqgame import systems

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="recompute these systems only")
    args = parser.parse_args(argv)
    data = json.loads(FILE.read_text(encoding="utf-8")) if args.only and FILE.exists() else {}
    rows = data.get("systems", {})
    for name in args.only or systems.names():
        print(f"{name} ...", file=sys.stderr, flush=True)
        rows[name] = row(name)
    out = {
        "about": "lqgame systems: the standing assumptions and the bracket of gamma* (rtol 1e-6) of each "
        "bundled system sampled at 0.1 s, written by tools/systems_levels.py",
        "dt": systems.DEFAULT_DT,
        "rtol": RTOL,
        "systems": {name: rows[name] for name in systems.names() if name in rows},
    }
    FILE.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
