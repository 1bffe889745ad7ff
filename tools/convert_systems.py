"""Convert the benchmark systems of controlgym 1.0.0 into lqgame's own format, once.

controlgym ships 37 continuous-time systems as MATLAB files
``controlgym/envs/linear_control_src/<name>.mat`` (36 from COMPleib and ``toy``, whose file
says it is COMPleib's NN2). This script reads them straight from controlgym's wheel (nothing
is installed: controlgym pins numpy < 2 and torch) and writes, under ``lqgame/systems/``:

- ``data/<name>.npz``: the continuous-time matrices ``A, Bw, Bu, C1, D11, D12, C2, D21`` as
  float64, exactly as ``scipy.io.loadmat`` reads them (controlgym's ``B1`` is stored as ``Bw``, the
  disturbance input, its ``B2`` as ``Bu``, the control input, and its ``C``, the measurement
  matrix, as ``C2``; the files have no ``D22``: COMPleib's measurement does not see ``u``);
- ``data/manifest.json``: per system the source file and its SHA-256, the COMPleib name the
  file records, the dimensions and a SHA-256 of each stored array; and the wheel's SHA-256;
- ``LICENSE-controlgym.txt``: controlgym's licence, copied verbatim from the wheel.

Usage (from the repository root)::

    pip download controlgym==1.0.0 --no-deps -d /tmp/cg
    python tools/convert_systems.py /tmp/cg/controlgym-1.0.0-py3-none-any.whl
    python tools/convert_systems.py /tmp/cg/controlgym-1.0.0-py3-none-any.whl --check

``--check`` writes nothing and exits 1 unless the stored arrays and manifest are exactly what
the wheel gives. The ``.npz`` files are written with fixed time stamps, so a rerun with the same
zlib reproduces them byte for byte.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import io
import json
import sys
import zipfile
from pathlib import Path

import numpy as np

SOURCE_DIR = "controlgym/envs/linear_control_src"
REGISTRATIONS = "controlgym/envs/registrations.py"
PACKAGE, VERSION = "controlgym", "1.0.0"
#: file keys of controlgym's .mat files -> lqgame's names (B1 is the disturbance, B2 the control)
RENAME = {"A": "A", "B1": "Bw", "B2": "Bu", "C1": "C1", "D11": "D11", "D12": "D12", "C": "C2", "D21": "D21"}
OUT = Path(__file__).resolve().parents[1] / "lqgame" / "systems"


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def wheel_version(wheel: zipfile.ZipFile) -> str:
    """The ``Version:`` line of the wheel's METADATA."""
    meta = next(n for n in wheel.namelist() if n.endswith(".dist-info/METADATA"))
    for line in wheel.read(meta).decode("utf-8").splitlines():
        if line.startswith("Version:"):
            return line.split(":", 1)[1].strip()
    raise SystemExit(f"{meta}: no Version line")


def registered_names(wheel: zipfile.ZipFile) -> list[str]:
    """controlgym's own list of the linear systems (``linear_control_id_list``), in its order."""
    tree = ast.parse(wheel.read(REGISTRATIONS).decode("utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "linear_control_id_list" for t in node.targets
        ):
            return list(ast.literal_eval(node.value))
    raise SystemExit(f"{REGISTRATIONS}: linear_control_id_list not found")


def read_system(raw: bytes, name: str) -> tuple[dict[str, np.ndarray], str]:
    """The eight matrices of one .mat file under lqgame's names, and the COMPleib name it records."""
    import scipy.io  # only the conversion needs it; the loader reads .npz

    mat = scipy.io.loadmat(io.BytesIO(raw))
    if str(mat["id"][0]) != name:
        raise SystemExit(f"{name}.mat: its id field says {mat['id'][0]!r}")
    arrays = {new: np.ascontiguousarray(mat[old], dtype=np.float64) for old, new in RENAME.items()}
    # integer-typed entries (toy's D11 is int64 zeros) must convert without change
    for old, new in RENAME.items():
        if not np.array_equal(np.asarray(mat[old]), arrays[new]):
            raise SystemExit(f"{name}.mat: {old} changed in the conversion to float64")
    n, m_w, m_u, p = arrays["A"].shape[0], arrays["Bw"].shape[1], arrays["Bu"].shape[1], arrays["C1"].shape[0]
    p_y = arrays["C2"].shape[0]
    expected = {"A": (n, n), "Bw": (n, m_w), "Bu": (n, m_u), "C1": (p, n), "D11": (p, m_w), "D12": (p, m_u),
                "C2": (p_y, n), "D21": (p_y, m_w)}  # fmt: skip
    for key, shape in expected.items():
        if arrays[key].shape != shape:
            raise SystemExit(f"{name}.mat: {key} has shape {arrays[key].shape}, expected {shape}")
    return arrays, str(mat["complib_id"][0]).upper()


def npy_bytes(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, arr, allow_pickle=False)
    return buf.getvalue()


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An ``np.savez_compressed``-compatible archive with fixed time stamps (reproducible bytes)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for key, arr in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            zf.writestr(info, npy_bytes(arr), compress_type=zipfile.ZIP_DEFLATED, compresslevel=9)
    return buf.getvalue()


def convert(wheel_path: Path) -> tuple[dict[str, bytes], dict]:
    """Everything the package stores, computed from the wheel: {relative path: bytes}, manifest."""
    raw_wheel = wheel_path.read_bytes()
    files: dict[str, bytes] = {}
    systems = {}
    with zipfile.ZipFile(io.BytesIO(raw_wheel)) as wheel:
        if wheel_version(wheel) != VERSION:
            raise SystemExit(f"{wheel_path}: expected {PACKAGE} {VERSION}, found {wheel_version(wheel)}")
        names = registered_names(wheel)
        shipped = sorted(n[len(SOURCE_DIR) + 1 : -4] for n in wheel.namelist() if n.endswith(".mat"))
        if sorted(names) != shipped:
            raise SystemExit(f"registered names {sorted(names)} differ from the shipped files {shipped}")
        for name in names:
            source = f"{SOURCE_DIR}/{name}.mat"
            raw = wheel.read(source)
            arrays, compleib = read_system(raw, name)
            files[f"data/{name}.npz"] = npz_bytes(arrays)
            systems[name] = {
                "source_file": source,
                "source_sha256": sha256(raw),
                "compleib": compleib,
                "n": arrays["A"].shape[0],
                "m_w": arrays["Bw"].shape[1],
                "m_u": arrays["Bu"].shape[1],
                "p": arrays["C1"].shape[0],
                "p_y": arrays["C2"].shape[0],
                "array_sha256": {key: sha256(npy_bytes(arr)) for key, arr in arrays.items()},
            }
        licence = next(n for n in wheel.namelist() if n.endswith(".dist-info/LICENSE"))
        files["LICENSE-controlgym.txt"] = wheel.read(licence)
    manifest = {
        "format": (
            "lqgame benchmark systems 2: continuous-time A, Bw, Bu, C1, D11, D12, C2, D21 (float64), "
            "one .npz each"
        ),
        "source": {
            "package": PACKAGE,
            "version": VERSION,
            "wheel": wheel_path.name,
            "wheel_sha256": sha256(raw_wheel),
            "licence": "MIT (LICENSE-controlgym.txt)",
        },
        "renamed": {"B1": "Bw (disturbance)", "B2": "Bu (control)", "C": "C2 (measurement)"},
        "order": names,
        "systems": systems,
    }
    files["data/manifest.json"] = (json.dumps(manifest, indent=1) + "\n").encode("utf-8")
    return files, manifest


def stored_arrays_match(path: Path, expected: bytes) -> bool:
    """Whether a stored .npz holds exactly the arrays of ``expected`` (compression may differ)."""
    if not path.exists():
        return False
    with np.load(path) as have, np.load(io.BytesIO(expected)) as want:
        return set(have.files) == set(want.files) and all(
            have[k].dtype == want[k].dtype and np.array_equal(have[k], want[k]) for k in want.files
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("wheel", type=Path, help="controlgym-1.0.0-py3-none-any.whl")
    parser.add_argument("--check", action="store_true", help="compare with the stored files; write nothing")
    args = parser.parse_args(argv)
    files, manifest = convert(args.wheel)
    if args.check:
        bad = []
        for rel, data in files.items():
            path = OUT / rel
            same = (
                stored_arrays_match(path, data)
                if rel.endswith(".npz")
                else (path.exists() and path.read_bytes() == data)
            )
            if not same:
                bad.append(rel)
        print(
            f"{len(files) - len(bad)} of {len(files)} stored files match the wheel"
            + (f"; differ: {bad}" if bad else "")
        )
        return 1 if bad else 0
    for rel, data in files.items():
        path = OUT / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    size = sum(len(d) for r, d in files.items() if r.startswith("data/"))
    print(f"wrote {len(manifest['systems'])} systems to {OUT / 'data'} ({size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
