"""What each recording shows on first open, as a PNG (``make screenshots``).

For every ``recordings/<ID>.rrd`` (written by ``make replicate``) this opens the
real Rerun viewer of the environment (``.venv/bin/rerun``, the version the
recordings were written with) in a 1600×1000 window on a virtual X display,
waits until the window has stopped changing (the recording is loaded and its
blueprint applied), and saves the display's framebuffer without the viewer's top
bar (menu, search and notices about this machine's software renderer, which a
reader's viewer does not show), reduced to a 256-colour palette so that
``docs/_static/recordings/<ID>.png`` stays small enough to commit (about 100 KB).

Set-up (Debian/Ubuntu, once, as root; ``make screenshots-setup`` does it)::

    apt-get install xvfb mesa-vulkan-drivers libgl1-mesa-dri libegl1 libxkbcommon-x11-0

Xvfb provides the display (``-fbdir``: its framebuffer as a file; ``-nocursor``: no
pointer in the picture, and no hover tooltip since nothing moves it), Mesa's
software Vulkan driver (lavapipe) renders without a GPU. Why not the viewer's own
``--screenshot-to``: it takes its picture ten frames after start-up, while Rerun
0.41 may still be streaming the file through its local catalog (a busy machine
gave pictures of a half-loaded C3 with the viewer's default layout).

Each viewer starts from a fresh home folder (as for a reader who opens the file
for the first time: no layout remembered from an earlier session), with its
analytics off (``CI``, ``TELEMETRY_ENABLED=false``, as for the recordings),
listening only on the loopback interface and on a port of its own (``--bind
127.0.0.1 --new``); it reads the file given and nothing else.

Options of ``python -m replication.screenshots``: ``--only ID ...`` (default every
recording found), ``--recordings DIR`` (default ``recordings/``), ``--out DIR``
(default ``docs/_static/recordings``), ``--raw DIR`` (also keep the full framebuffer
PNGs there).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Self

from .paths import REPO_ROOT, committed

__all__ = ["DOCS_STATIC", "WINDOW", "compress", "main", "missing_tools", "read_xwd", "screenshot"]

#: where the docs page ``docs/recordings.md`` finds the screenshots
DOCS_STATIC = REPO_ROOT / "docs" / "_static" / "recordings"
#: the viewer's window, in pixels (the size a reader's laptop screen gives it)
WINDOW = (1600, 1000)
#: the viewer's top bar (menu, search, notices), cut from the pictures
TOP_BAR = 34
VULKAN_ICD = Path("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")
SETUP = "apt-get install xvfb mesa-vulkan-drivers libgl1-mesa-dri libegl1 libxkbcommon-x11-0"


def missing_tools() -> list[str]:
    """What the set-up lacks: ``Xvfb``, Mesa's software Vulkan driver."""
    out = [] if shutil.which("Xvfb") else ["Xvfb"]
    if not VULKAN_ICD.exists():
        out.append(f"Mesa's software Vulkan driver ({VULKAN_ICD})")
    return out


def _free_display() -> int:
    """A display number no X server (of any user of this machine) holds."""
    for n in range(90, 200):
        if not Path(f"/tmp/.X{n}-lock").exists() and not Path(f"/tmp/.X11-unix/X{n}").exists():
            return n
    raise RuntimeError("no free X display number in :90-:199")


def read_xwd(path: Path):
    """The picture in an X window dump (the format of Xvfb's ``-fbdir`` file), as a Pillow RGB image.

    Reads the 24-bit true-colour dumps Xvfb writes (32 bits per pixel); the header is
    25 big-endian 32-bit fields, then the window name and the colour map.
    """
    import numpy as np
    from PIL import Image

    data = Path(path).read_bytes()
    fields = struct.unpack(">25I", data[:100])
    header_size, version, width, height = fields[0], fields[1], fields[4], fields[5]
    byte_order, bits_per_pixel, bytes_per_line, ncolors = fields[7], fields[11], fields[12], fields[19]
    if version != 7 or bits_per_pixel != 32:
        raise ValueError(
            f"path: expected a 32-bit XWD (version 7) file; found version {version}, {bits_per_pixel} bits"
        )
    start = header_size + 12 * ncolors
    rows = np.frombuffer(data, np.uint8, count=bytes_per_line * height, offset=start).reshape(
        height, bytes_per_line
    )
    px = rows[:, : 4 * width].reshape(height, width, 4)
    rgb = px[..., [2, 1, 0]] if byte_order == 0 else px[..., [1, 2, 3]]  # 0x00RRGGBB in either byte order
    return Image.fromarray(np.ascontiguousarray(rgb), "RGB")


class _Display:
    """A virtual X display (Xvfb) whose framebuffer is a file, stopped on exit.

    Parameters
    ----------
    size : tuple of int
        The screen's width and height in pixels.
    folder : pathlib.Path
        Where the server writes its framebuffer.
    """

    def __init__(self, size: tuple[int, int], folder: Path):
        self.number = _free_display()
        self.name = f":{self.number}"
        self.framebuffer = folder / "Xvfb_screen0"
        self._proc = subprocess.Popen(
            ["Xvfb", self.name, "-screen", "0", f"{size[0]}x{size[1]}x24", "-nolisten", "tcp"]
            + ["-extension", "Composite", "-nocursor", "-fbdir", str(folder)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )

    def __enter__(self) -> Self:
        """Wait (up to 10 s) until the server accepts connections and its framebuffer exists."""
        socket = Path(f"/tmp/.X11-unix/X{self.number}")
        for _ in range(100):  # up to 10 s for the server to accept connections
            if (socket.exists() and self.framebuffer.exists()) or self._proc.poll() is not None:
                break
            time.sleep(0.1)
        if self._proc.poll() is not None or not socket.exists():
            raise RuntimeError(f"Xvfb did not start on {self.name}")
        return self

    def __exit__(self, *exc) -> None:
        """Stop the server (killed if it has not stopped within 10 s)."""
        self._proc.terminate()
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover
            self._proc.kill()


def _viewer() -> Path:
    """The Rerun viewer's executable (``$RERUN``, or the one installed beside this Python)."""
    exe = Path(os.environ.get("RERUN") or Path(sys.executable).parent / "rerun")
    if not exe.exists():
        raise FileNotFoundError(f"no Rerun viewer at {exe} (make install, or set RERUN)")
    return exe


def _viewer_env(display: str, home: Path) -> dict:
    """The viewer's environment: the display, software Vulkan, a fresh home, analytics off."""
    env = dict(os.environ, DISPLAY=display, WGPU_BACKEND="vulkan", HOME=str(home))
    for var, sub in (("XDG_RUNTIME_DIR", "run"), ("XDG_DATA_HOME", "data"), ("XDG_CONFIG_HOME", "config")):
        (home / sub).mkdir(mode=0o700)
        env[var] = str(home / sub)
    env.update({"XDG_CACHE_HOME": str(home / "data"), "CI": "1", "TELEMETRY_ENABLED": "false"})
    env.pop("FORCE_RERUN_ANALYTICS", None)
    return env


def screenshot(rrd: Path, display: _Display, *, settle: int = 3, poll: float = 2.0, timeout: float = 240.0):
    """The viewer's window showing ``rrd``, once it has not changed for ``settle`` polls ``poll`` s apart."""
    import numpy as np

    with tempfile.TemporaryDirectory(prefix="lqgame-viewer-") as home:
        cmd = [str(_viewer()), "--bind", "127.0.0.1", "--new", "--window-size", "x".join(map(str, WINDOW))]
        # .venv/bin/rerun is a Python launcher that starts the viewer binary as its child: a session of
        # their own lets both be stopped together
        proc = subprocess.Popen(
            [*cmd, str(rrd)],
            env=_viewer_env(display.name, Path(home)),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            t0, last, same = time.monotonic(), None, 0
            while same < settle:
                if proc.poll() is not None:
                    tail = "\n".join(proc.stderr.read().strip().splitlines()[-5:])
                    raise RuntimeError(f"the viewer quit showing {rrd} (exit {proc.returncode}):\n{tail}")
                if time.monotonic() - t0 > timeout:
                    raise RuntimeError(f"the viewer's window kept changing for {timeout:.0f} s showing {rrd}")
                time.sleep(poll)
                image = read_xwd(display.framebuffer)
                pixels = np.asarray(image)
                changed = last is None or not np.array_equal(pixels, last) or not pixels.any()
                same = 0 if changed else same + 1
                last = pixels
        finally:
            _stop(proc)
    return image


def _stop(proc: subprocess.Popen) -> None:
    """Stop the viewer's process group (the launcher and the viewer it started)."""
    for sig, wait in ((signal.SIGTERM, 20), (signal.SIGKILL, 10)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait)
            break
        except subprocess.TimeoutExpired:  # pragma: no cover
            continue
    # the launcher gone, make sure the viewer binary (same group) is too
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def compress(image, out: Path, colors: int = 256) -> Path:
    """``image`` without the top bar, reduced to a ``colors``-colour palette, written as an optimized PNG."""
    from PIL import Image

    body = image.crop((0, TOP_BAR, image.width, image.height))
    body.quantize(colors=colors, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(
        out, format="PNG", optimize=True
    )
    return out


def _parser() -> argparse.ArgumentParser:
    """The command line of ``python -m replication.screenshots``."""
    p = argparse.ArgumentParser(prog="python -m replication.screenshots", description=__doc__.split("\n")[0])
    p.add_argument("--only", nargs="+", metavar="ID", help="recordings to take (e.g. C3 C1-C2)")
    p.add_argument("--recordings", type=Path, default=committed().recordings, help="folder of <ID>.rrd")
    p.add_argument("--out", type=Path, default=DOCS_STATIC, help="folder for the compressed <ID>.png")
    p.add_argument("--raw", type=Path, help="also keep the full framebuffer PNGs in this folder")
    return p


def main(argv: list[str] | None = None) -> int:
    """Take the screenshot of each recording; return the exit code (1 if one failed, 2 if none could run)."""
    args = _parser().parse_args(argv)
    # stopped with SIGTERM (make interrupted, a timeout): still stop the viewer and Xvfb on the way out
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    lacking = missing_tools()
    if lacking:
        print(f"screenshots: missing {', '.join(lacking)}; install them with:\n  {SETUP}", file=sys.stderr)
        return 2
    files = sorted(args.recordings.glob("*.rrd"))
    if args.only:
        files = [f for f in files if f.stem in args.only]
    if not files:
        print(f"screenshots: no recordings in {args.recordings} (run make replicate first)", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    if args.raw:
        args.raw.mkdir(parents=True, exist_ok=True)
    failures = 0
    with tempfile.TemporaryDirectory(prefix="lqgame-xvfb-") as fb, _Display(WINDOW, Path(fb)) as display:
        for rrd in files:
            t0 = time.perf_counter()
            try:
                image = screenshot(rrd, display)
            except (RuntimeError, OSError, ValueError) as exc:
                failures += 1
                print(f"[{rrd.stem}] FAILED: {exc}", file=sys.stderr)
                continue
            if args.raw:
                image.save(args.raw / f"{rrd.stem}.png")
            png = compress(image, args.out / f"{rrd.stem}.png")
            kb = png.stat().st_size / 1024
            print(f"[{rrd.stem}] {png} ({kb:.0f} KB) in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
