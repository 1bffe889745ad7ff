"""Every output path of the replication, from one place.

Layout under an output root (default: the repository root)::

    figures/<FIGURE>            one PNG per figure (committed)
    results/<ID>.json           the numbers behind it (committed)
    results/SUMMARY.md          table of headline numbers (committed; included by docs/replication.md)
    recordings/<ID>.rrd         Rerun recording of every run (not committed)

Every file is written whole to a hidden temporary beside it (``.<name>.<pid>.<hex>.tmp``) and
renamed into place; a run deletes the temporaries that runs killed earlier left in these
folders (:mod:`replication.atomic`).

``--quick`` runs write to a scratch root (``<tmp>/lqgame-replication-quick`` unless
``--out`` names another folder) and refuse to write over the committed outputs.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["REPO_ROOT", "README", "Paths", "committed", "scratch", "resolve"]

#: the repository root (this file is ``<root>/replication/paths.py``)
REPO_ROOT = Path(__file__).resolve().parents[1]
#: the repository's README (no generator writes into it; the headline numbers are in results/SUMMARY.md)
README = REPO_ROOT / "README.md"


@dataclass(frozen=True)
class Paths:
    """Output folders under one root."""

    root: Path

    @property
    def figures(self) -> Path:
        """``<root>/figures``: one PNG per claim module."""
        return self.root / "figures"

    @property
    def results(self) -> Path:
        """``<root>/results``: the numbers behind each figure."""
        return self.root / "results"

    @property
    def recordings(self) -> Path:
        """``<root>/recordings``: one Rerun recording per figure (not committed)."""
        return self.root / "recordings"

    @property
    def summary(self) -> Path:
        """``<root>/results/SUMMARY.md``: the headline numbers of every results file."""
        return self.results / "SUMMARY.md"

    def figure(self, name: str) -> Path:
        """``figures/<name>`` (``name`` is a claim module's ``FIGURE``)."""
        return self.figures / name

    def result(self, figure_id: str) -> Path:
        """``results/<ID>.json``."""
        return self.results / f"{figure_id}.json"

    def recording(self, figure_id: str) -> Path:
        """``recordings/<ID>.rrd``."""
        return self.recordings / f"{figure_id}.rrd"

    @property
    def is_committed(self) -> bool:
        """Whether these are the repository's committed outputs."""
        return self.root.resolve() == REPO_ROOT

    def make(self) -> Paths:
        """Create the three folders (if they are not there); return ``self``."""
        for d in (self.figures, self.results, self.recordings):
            d.mkdir(parents=True, exist_ok=True)
        return self


def committed() -> Paths:
    """The committed outputs: ``figures/``, ``results/`` (and ``recordings/``) of the repository.

    Raises
    ------
    ValueError
        If this package is not in a checkout of the repository (a copy installed by a wheel, which has
        no committed outputs beside it).
    """
    if not (REPO_ROOT / "pyproject.toml").is_file() or not (REPO_ROOT / "results").is_dir():
        raise ValueError(
            f"replication: expected a checkout of the repository (make install, an editable install); "
            f"found a copy installed at {REPO_ROOT}: give --out DIR, or run it from a checkout"
        )
    return Paths(REPO_ROOT)


def scratch(name: str = "quick") -> Paths:
    """A scratch root outside the repository: ``<tmp>/lqgame-replication-<name>``."""
    return Paths(Path(tempfile.gettempdir()) / f"lqgame-replication-{name}")


def resolve(out: str | Path | None, quick: bool) -> Paths:
    """The output root of a run.

    Raises
    ------
    ValueError
        If a ``--quick`` run would write into the committed outputs.
    """
    if out is None:
        return scratch("quick") if quick else committed()
    paths = Paths(Path(out).resolve())
    if quick:
        protected = (REPO_ROOT, REPO_ROOT / "figures", REPO_ROOT / "results")
        if any(paths.root == p or p in paths.root.parents for p in protected[1:]) or paths.root == REPO_ROOT:
            raise ValueError(
                f"--out: a --quick run never writes over the committed outputs; "
                f"expected a scratch folder, found {paths.root}"
            )
    return paths
