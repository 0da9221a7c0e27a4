"""coriolis: the vibrating tube of a Coriolis mass-flow meter, its criteria and their exact
derivatives to the tube's shape (Hakvoort et al., "Modeling a Coriolis Mass Flow Meter for Shape
Optimization"), from Python.

The functions mirror the command line: each returns the dictionary that the matching command
prints with ``--json`` (the keys and SI units of the README), with node positions and mode shapes
as numpy arrays. A tube is a tube file's path (``str`` or ``os.PathLike``), its TOML text, or a
dictionary with the tube-file schema (numbers may be numpy scalars or arrays).

Errors: a ``ValueError`` carrying the command line's message (file and key named) for a value the
model refuses, a ``TypeError`` for an argument of the wrong type. Each computation runs off the
Python thread: other threads go on meanwhile, and Ctrl-C (KeyboardInterrupt) returns at once and
stops the computation at its next progress report (within one parameter of a gradient check or of
gradients, one iteration of an optimization; a plain analysis finishes in the background, its
result dropped).
"""

from __future__ import annotations

import json
import math
import numbers
import os
import sys
from typing import Any, Mapping, Union

import numpy as np

from . import _core

__all__ = ["analyze", "gradients", "gradcheck", "sweep", "optimize", "Tube"]
__version__ = _core.__version__

Tube = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _plain(value: Any, key: str) -> Any:
    """``value`` with numpy scalars and arrays as Python numbers and lists, mappings as dicts;
    a non-finite number or a value of another type is a ValueError naming its ``key``."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v, f"{key}.{k}" if key else str(k)) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        if not math.isfinite(value):
            raise ValueError(f"<tube>: {key}: must be a finite number, got {value}")
        return float(value)
    raise ValueError(f"<tube>: {key}: expected a number, a string, a list or a table, got {type(value).__name__}")


def _source(tube: Tube) -> tuple[str, str]:
    """The tube as (kind, text) for the native module: a path, TOML text or JSON of a dict."""
    if isinstance(tube, Mapping):
        return "json", json.dumps(_plain(tube, ""))
    if isinstance(tube, os.PathLike):
        return "path", os.fspath(tube)
    if isinstance(tube, str):
        # An existing file is a path (its name may hold an `=`); else a TOML text has a table or a
        # key, and a path neither a newline nor an `=`.
        if os.path.isfile(tube) or not ("\n" in tube or "=" in tube):
            return "path", tube
        return "toml", tube
    raise TypeError(f"tube: expected a path, a TOML string or a dict, got {type(tube).__name__}")


def _count(name: str, value: Any) -> int:
    """An integer argument (not a bool, not a float)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__} {value!r}")
    if value < 1:
        raise ValueError(f"{name}: must be 1 or more, got {value}")
    if value > sys.maxsize:
        raise ValueError(f"{name}: {value} is too large")
    return int(value)


def _flag(name: str, value: Any) -> bool:
    """A boolean argument (`"no"` is not False)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {type(value).__name__} {value!r}")
    return bool(value)


def _flow(value: Any) -> float | None:
    """The ``pressure_flow`` argument (kg/s) or None; its range is checked by the module's core."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"pressure_flow: expected a number (kg/s) or None, got {type(value).__name__}")
    return float(value)


def _vectors(rows: list) -> np.ndarray:
    return np.asarray(rows, dtype=float).reshape(-1, 3)


def analyze(tube: Tube, *, modes: int = 6, pressure_flow: float | None = None, accuracy: bool = False) -> dict:
    """``coriolis analyze --json``: omega (rad/s), z (rad s/kg), the listed modes, the criteria.

    ``modes`` is the number of modes to list (``--modes``, 1 to 100; the list reaches the drive
    mode and the mode above it); ``pressure_flow`` is the flow (kg/s) of the reported pressure drop
    (``--pressure-flow``; default: the tube's ``fluid.mass_flow``, which also sets the flow of the
    phase difference and which a dict tube changes); ``accuracy`` adds the
    discretization error estimate (``--accuracy``). Numpy arrays: ``node_positions_m`` (nodes x
    3, m), each mode's ``shape_m_per_sqrt_kg`` (nodes x 3, m/sqrt(kg): at unit modal mass) and
    ``drive_mode_shape`` (nodes x 3, complex, m/sqrt(kg)).

    Raises ValueError for a tube the model refuses (file and key named), TypeError for an
    argument of the wrong type.
    """
    kind, text = _source(tube)
    raw = _core.analyze(kind, text, _count("modes", modes), _flow(pressure_flow), _flag("accuracy", accuracy))
    result = json.loads(raw)
    result["node_positions_m"] = _vectors([n["position_m"] for n in result["nodes"]])
    for mode in result["modes"]:
        mode["shape_m_per_sqrt_kg"] = _vectors(mode["shape_m_per_sqrt_kg"])
    shape = result["drive_mode_shape"]
    real = _vectors([n["real_m_per_sqrt_kg"] for n in shape])
    result["drive_mode_shape"] = real + 1j * _vectors([n["imaginary_m_per_sqrt_kg"] for n in shape])
    return result


def _names(label: str, names: Union[str, list, tuple]) -> str:
    """A comma-separated list of names, from a string or a list of strings."""
    if isinstance(names, str):
        return names
    if isinstance(names, (list, tuple)) and names and all(isinstance(n, str) for n in names):
        return ",".join(names)
    raise TypeError(f"{label}: expected \"all\", a comma-separated string or a non-empty list of names, got {names!r}")


def gradients(
    tube: Tube,
    params: Union[str, list] = "all",
    criteria: Union[str, list] = "all",
    *,
    modes: int = 6,
    pressure_flow: float | None = None,
) -> dict:
    """The hand-derived gradients of ``analyze --gradients``: ``parameters`` and ``criteria``
    (name lists, with ``parameter_units`` and ``criterion_units``) and ``jacobian``, a numpy
    array (criteria x parameters) in SI units of the criterion per SI unit of the parameter.

    ``params`` and ``criteria`` are ``"all"``, a comma-separated string or a list of names
    (``outer_diameter``, ``segment.1.angle``, ``node.8.y``; ``omega``, ``z``, ``mode.2.omega``, as
    ``gradcheck --help`` lists them); ``modes`` and ``pressure_flow`` are ``analyze``'s (``--modes``,
    ``--pressure-flow``: the pressure drop's rates at that flow). Raises ValueError for a name
    or a tube the model refuses, TypeError for an argument of the wrong type.
    """
    kind, text = _source(tube)
    raw = _core.gradients(
        kind, text, _names("params", params), _names("criteria", criteria), _count("modes", modes), _flow(pressure_flow)
    )
    result = json.loads(raw)
    shape = (len(result["criteria"]), len(result["parameters"]))
    result["jacobian"] = np.asarray(result["jacobian"], dtype=float).reshape(shape)
    return result


def gradcheck(tube: Tube, params: Union[str, list] = "all", criteria: Union[str, list] = "all") -> dict:
    """``coriolis gradcheck --json``: hand-derived, dual-number and finite-difference derivatives
    of each criterion to each parameter, row by row (``parameter``, ``unit``, ``quantity``,
    ``quantity_unit``, ``hand``, ``dual``, ``fd``, ``fd_step``, the relative differences and
    ``pass``), with ``all_pass``. A failed check is a result (``all_pass`` False), not an
    exception (the command line exits 3). Names as for ``gradients``.
    """
    kind, text = _source(tube)
    return json.loads(_core.gradcheck(kind, text, _names("params", params), _names("criteria", criteria)))


def _end(name: str, value: Any) -> float | None:
    """A sweep's end (a factor, or a value with ``absolute``) or None for the default."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a number or None, got {type(value).__name__}")
    return float(value)


def sweep(
    tube: Tube,
    param: str,
    *,
    from_: float | None = None,
    to: float | None = None,
    steps: int = 9,
    absolute: bool = False,
) -> dict:
    """``coriolis sweep TUBE --param PARAM --json``: omega, z and their hand-derived derivatives
    (with the central-difference slopes between neighbours) over ``steps`` points from ``from_``
    to ``to``, factors of the nominal value (default 0.9 and 1.1, taken in short of the edge
    where the tube would be invalid, said in ``notes``) or, with ``absolute``, the parameter's
    values (SI: m, rad; both ends needed), as for a parameter whose nominal value is 0. The
    points' columns are also numpy arrays under ``columns`` (``value``, ``omega_rad_s``,
    ``d_omega``, ``sensitivity_rad_s_per_kg``, ``d_sensitivity``; NaN for the rates of a point
    whose drive frequency is repeated, which has none). A point that cannot be analysed is listed
    under ``failures``; an invalid range raises ValueError.
    """
    kind, text = _source(tube)
    if not isinstance(param, str):
        raise TypeError(f"param: expected a parameter name, got {type(param).__name__}")
    raw = _core.sweep(
        kind, text, param, (_end("from_", from_), _end("to", to)), _count("steps", steps), _flag("absolute", absolute)
    )
    result = json.loads(raw)
    keys = ["value", "omega_rad_s", "d_omega", "sensitivity_rad_s_per_kg", "d_sensitivity"]
    # A point without rates (a repeated drive frequency) has NaN in the rate columns.
    result["columns"] = {k: np.asarray([p.get(k, math.nan) for p in result["points"]], dtype=float) for k in keys}
    return result


def optimize(problem: Union[str, "os.PathLike[str]"], *, method: str = "slsqp", compare: bool = False) -> dict:
    """``coriolis optimize PROBLEM --json`` for a problem file (``method`` ``"slsqp"`` or
    ``"cobyla"``; both with ``compare``, as ``--compare``), plus ``tube_file``: the optimized
    tube file's text (of the best start, by the first method). With no feasible design the
    result says so (``feasible`` False) and ``tube_file`` is the least infeasible design seen,
    which the command line writes only with ``--write-infeasible``; no exception is raised.
    """
    if not isinstance(problem, (str, os.PathLike)):
        raise TypeError(f"problem: expected the path of a problem file, got {type(problem).__name__}")
    if not isinstance(method, str):
        raise TypeError(f"method: expected \"slsqp\" or \"cobyla\", got {method!r}")
    report, tube = _core.optimize(os.fspath(problem), method, _flag("compare", compare))
    result = json.loads(report)
    result["tube_file"] = tube
    return result
