"""``lqgame hinf``: plant files, the bracket of gamma* and the design, as JSON and as a summary."""

from __future__ import annotations

import argparse
import json

from ..errors import AssumptionError, InvalidGameError, InvalidOptionError, LQGameError
from ..monitor import Progress
from .bundled import bundled_plant
from .exits import EXIT_NOT_CONVERGED, EXIT_OK
from .output import format_matrix, matrix, number

__all__ = ["HINF_DEFAULT_LEVEL", "read_system", "run_hinf"]


#: the keys of a plant file: required, then optional
_SYSTEM_KEYS = ("A", "Bw", "Bu", "C1", "D12")
_SYSTEM_OPTIONAL = ("D11", "C2", "D21", "D22", "dt", "name", "source")
#: the level designed for when --gamma is not given, in units of gamma_hi
HINF_DEFAULT_LEVEL = 1.1


def read_system(path: str, stdin):
    """The plant of a plant file (``-``: standard input) or a bundled system, validated (errors name the key).

    Parameters
    ----------
    path : str
        The ``SYSTEM.json`` argument.
    stdin : file-like
        The command's standard input.
    """
    from ..hinf import Plant, as_plant

    bundled = bundled_plant(path)
    if bundled is not None:
        return bundled
    where = "<stdin>" if path == "-" else path
    try:
        if path == "-":
            text = stdin.read()
        else:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        data = json.loads(text)
    except OSError as exc:
        raise InvalidGameError(f"{where}: cannot read plant file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InvalidGameError(f"{where}: not a text file (expected UTF-8 JSON)") from None
    except json.JSONDecodeError as exc:
        raise InvalidGameError(
            f"{where}: malformed JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    if not isinstance(data, dict):
        raise InvalidGameError(f"{where}: expected a JSON object with keys {', '.join(_SYSTEM_KEYS)}")
    missing = [k for k in _SYSTEM_KEYS if k not in data]
    unknown = sorted(set(data) - set(_SYSTEM_KEYS) - set(_SYSTEM_OPTIONAL))
    if missing or unknown:
        what = (
            f"missing required key(s) {', '.join(missing)}"
            if missing
            else f"unknown key(s) {', '.join(unknown)}"
        )
        raise InvalidGameError(f"{where}: {what}; expected {', '.join(_SYSTEM_KEYS + _SYSTEM_OPTIONAL)}")
    try:
        return as_plant(Plant(**{k: data.get(k) for k in _SYSTEM_KEYS + _SYSTEM_OPTIONAL}))
    except LQGameError as exc:
        raise type(exc)(f"{where}: {exc}") from None


def _bracket_json(opt) -> dict:
    return {
        "information": opt.information,
        "gamma_lo": opt.gamma_lo,
        "gamma_hi": opt.gamma_hi,
        "lo_failed": None if opt.lo_test is None else opt.lo_test.failed,
        "lo_reason": opt.lo_reason,
        "bracket_tests": opt.bracket_tests,
        "rtol": opt.rtol,
        "bracket_converged": opt.converged,
        "bracket_reason": opt.reason,
        "unresolved": [{"gamma": t.gamma, "condition": t.failed, "reason": t.reason} for t in opt.unresolved],
    }


def _norm_json(design) -> dict:
    return {
        "hinf_norm": design.hinf_norm,
        "hinf_norm_upper": number(design.norm.upper),
        "peak_frequency": design.norm.peak_frequency,
        "spectral_radius": design.spectral_radius,
        "converged": design.converged,
        "reason": design.reason,
    }


def _output_design_json(design, opt) -> dict:
    """``lqgame hinf`` on a plant with a measurement: the bracket, the controller and its certificate."""
    controller = {
        "A": matrix(design.A_K),
        "B": matrix(design.B_K),
        "C": matrix(design.C_K),
        "D": matrix(design.D_K),
    }
    conditioning = {k: number(v) for k, v in design.conditioning.items() if k != "filter"}
    return {
        **_bracket_json(opt), "gamma": design.gamma, "method": design.method, "convention": design.convention,
        "controller": controller, "X": matrix(design.test.X), "Y": matrix(design.test.Y),
        "coupling": design.test.coupling, "conditioning": conditioning, **_norm_json(design),
    }  # fmt: skip


def _design_json(design, opt) -> dict:
    if opt.information == "output":
        return _output_design_json(design, opt)
    out = {
        **_bracket_json(opt),
        "gamma": design.gamma,
        "method": design.method,
        "convention": design.convention,
        "K": matrix(design.K),
        "L": matrix(design.L),
        "X": matrix(design.X),
        **_norm_json(design),
    }
    if design.sweep is not None:
        out["K_error"], out["X_error"] = number(design.K_error), number(design.X_error)
        out["levels"] = [
            {"gamma": d.gamma, "iterations": d.iterations, "hinf_norm": d.hinf_norm, "converged": d.converged}
            for d in design.sweep.levels
        ]
    return out


def _wide(opt) -> list[str]:
    """The line of a bracket not narrowed to its rtol, with the search's reason (none when it was)."""
    return [] if opt.converged else [f"  the bracket is wider than rtol: {opt.reason}"]


def _summary_output(design, opt) -> str:
    worst = max((v for k, v in design.conditioning.items() if k != "filter"), default=1.0)
    lines = [
        f"output feedback: gamma* in [{opt.gamma_lo:.10g}, {opt.gamma_hi:.10g}] ({opt.bracket_tests} level "
        "tests, "
        f"rtol {opt.rtol:g})",
        *_wide(opt),
        f"  at gamma_lo: {opt.lo_reason}",
        f"design at gamma = {design.gamma:.10g} (central controller): {design.reason}",
        f"  ||T_zw||_inf = {design.hinf_norm:.10g} at theta = {design.norm.peak_frequency:.6g} rad/sample, "
        f"rho(closed loop) = {design.spectral_radius:.6g}",
        f"  rho(X Y) / gamma^2 = {design.test.coupling:.6g}; "
        f"largest condition number in the formulas {worst:.3g}",
        f"  controller: {design.convention}",
    ]
    for name, M in (("A_K", design.A_K), ("B_K", design.B_K), ("C_K", design.C_K), ("D_K", design.D_K)):
        lines.append(f"  {name} = {format_matrix(M, ' ' * 8)}")
    return "\n".join(lines)


def _summary_hinf(design, opt) -> str:
    if opt.information == "output":
        return _summary_output(design, opt)
    lines = [
        f"gamma* in [{opt.gamma_lo:.10g}, {opt.gamma_hi:.10g}] ({opt.bracket_tests} level tests, "
        f"rtol {opt.rtol:g})",
        *_wide(opt),
        f"  at gamma_lo: {opt.lo_reason}",
        f"design at gamma = {design.gamma:.10g} ({design.method}): {design.reason}",
        f"  ||T_zw||_inf = {design.hinf_norm:.10g} at theta = {design.norm.peak_frequency:.6g} rad/sample, "
        f"rho(A - Bu K) = {design.spectral_radius:.6g}",
        f"  convention: {design.convention}",
    ]
    if design.sweep is not None:
        its = [d.iterations for d in design.sweep.levels]
        lines.append(
            f"  {len(its)} levels, leader iterations per level {its}; "
            f"||K - K*||/||K*|| = {design.K_error:.3g}, ||X - X*||/||X*|| = {design.X_error:.3g}"
        )
    for name, M in (("K", design.K), ("L", design.L), ("X", design.X)):
        lines.append(f"  {name} = {format_matrix(M, ' ' * 6)}")
    return "\n".join(lines)


def _information(plant, args: argparse.Namespace) -> tuple[str, str | None]:
    """The pattern designed for, and why a measured plant gets a state feedback (``None`` if it does not).

    Output feedback when the plant has a measurement (``C2``, ``D21``), ``--state-feedback`` is not
    given and the output-feedback standing assumptions hold; a measured plant whose filter-side
    assumptions fail (as on most bundled systems) gets a state feedback, and the summary says why.
    With ``--output-feedback`` either case is refused instead (``AssumptionError``, exit 3).
    """
    from ..hinf.standing import standing_assumptions

    if args.output_feedback and not plant.measured:
        raise AssumptionError("--output-feedback: the plant has no measurement (C2 and D21)")
    if not plant.measured or args.state_feedback:
        return "state", None
    failures = standing_assumptions(plant, information="output").failures
    if not failures:
        return "output", None
    name, reason = failures[0]
    if args.output_feedback:
        raise AssumptionError(
            f"--output-feedback: the output-feedback standing assumption '{name}' fails ({reason})"
        )
    return "state", (
        f"the plant has a measurement, but the output-feedback standing assumption '{name}' fails "
        f"({reason}): a state feedback is designed"
    )


def run_hinf(args: argparse.Namespace, stdin, progress=None) -> tuple[int, dict, str]:
    """``lqgame hinf``: the bracket of gamma*, then the design at ``--gamma`` (default 1.1 gamma_hi).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    stdin : file-like
        The command's standard input (``-``).
    progress : callable, optional
        The terminal's progress callback.
    """
    from ..hinf import optimal_level, synthesize

    plant = read_system(args.system, stdin)
    if progress is not None:
        progress(Progress(stage="standing assumptions"))
    information, why_state = _information(plant, args)
    if information == "output" and args.method != "exact":
        raise InvalidOptionError(
            f"--method {args.method}: the leaders design state feedback; the plant file has C2 and D21, so "
            "the design is the central output-feedback controller (--method exact), or add --state-feedback"
        )
    if information == "state" and plant.measured:
        plant = plant.without_measurement()
    rtol = 1e-6 if args.rtol is None else args.rtol
    opt = optimal_level(plant, information=information, rtol=rtol, progress=progress)
    gamma = HINF_DEFAULT_LEVEL * opt.gamma_hi if args.gamma is None else args.gamma
    extra = {}
    if args.method != "exact":
        extra = {"tol": 1e-10 if args.tol is None else args.tol, "max_iter": args.max_iter or 10_000}
    design = synthesize(
        plant, gamma, information=information, method=args.method, bracket=opt, progress=progress, **extra
    )
    code = EXIT_OK if design.converged and opt.converged else EXIT_NOT_CONVERGED
    payload, summary = _design_json(design, opt), _summary_hinf(design, opt)
    if design.converged and not opt.converged:  # the run's verdict: the design's and the bracket's
        payload["converged"], payload["reason"] = False, f"the gamma* bracket: {opt.reason}"
    if why_state is not None:
        payload["state_feedback_because"] = why_state
        summary = f"{why_state}\n{summary}"
    return code, payload, summary
