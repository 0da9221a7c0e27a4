"""coriolis: the vibrating tube of a Coriolis mass-flow meter, its criteria and their exact
derivatives to the tube's shape (Hakvoort et al., "Modeling a Coriolis Mass Flow Meter for Shape
Optimization"), from Python.

The functions mirror the command line: each returns the dictionary that the matching command
prints with ``--json`` (the keys and SI units of the README), with node positions and mode shapes
as numpy arrays. A tube is a tube file's path, its TOML text, or a dictionary with the tube-file
schema. Every error is a ``ValueError`` carrying the command line's message (file and key named).
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Union

import numpy as np

from . import _core

__all__ = ["analyze", "gradients", "gradcheck", "optimize", "Tube"]
__version__ = _core.__version__

Tube = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _source(tube: Tube) -> tuple[str, str]:
    """The tube as (kind, text) for the native module: a path, TOML text or JSON of a dict."""
    if isinstance(tube, Mapping):
        return "json", json.dumps(tube)
    if isinstance(tube, os.PathLike):
        return "path", os.fspath(tube)
    if isinstance(tube, str):
        # A TOML text has a table or a key; a path has neither a newline nor an `=`.
        if "\n" in tube or "=" in tube:
            return "toml", tube
        return "path", tube
    raise ValueError(f"tube: expected a path, a TOML string or a dict, got {type(tube).__name__}")


def _vectors(rows: list) -> np.ndarray:
    return np.asarray(rows, dtype=float).reshape(-1, 3)


def analyze(tube: Tube, *, modes: int = 6, mass_flow: float | None = None, accuracy: bool = False) -> dict:
    """``coriolis analyze --json``: omega (rad/s), z (rad s/kg), the listed modes, the criteria.

    ``mass_flow`` is the flow (kg/s) of the reported pressure drop (``--pressure-flow``; default:
    the tube's ``fluid.mass_flow``); ``accuracy`` adds the discretization error estimate
    (``--accuracy``). Numpy arrays: ``node_positions_m`` (nodes x 3, m), each mode's ``shape_m_per_sqrt_kg``
    (nodes x 3, m/sqrt(kg): at unit modal mass) and ``drive_mode_shape`` (nodes x 3, complex,
    m/sqrt(kg)).
    """
    kind, text = _source(tube)
    result = json.loads(_core.analyze(kind, text, int(modes), mass_flow, bool(accuracy)))
    result["node_positions_m"] = _vectors([n["position_m"] for n in result["nodes"]])
    for mode in result["modes"]:
        mode["shape_m_per_sqrt_kg"] = _vectors(mode["shape_m_per_sqrt_kg"])
    shape = result["drive_mode_shape"]
    result["drive_mode_shape"] = _vectors([n["real_m_per_sqrt_kg"] for n in shape]) + 1j * _vectors([n["imaginary_m_per_sqrt_kg"] for n in shape])
    return result


def _names(names: Union[str, list]) -> str:
    return names if isinstance(names, str) else ",".join(names)


def gradients(tube: Tube, params: Union[str, list] = "all", criteria: Union[str, list] = "all") -> dict:
    """The hand-derived gradients of ``analyze --gradients``: ``parameters`` and ``criteria``
    (name lists, with ``parameter_units`` and ``criterion_units``) and ``jacobian``, a numpy
    array (criteria x parameters) in SI units of the criterion per SI unit of the parameter."""
    kind, text = _source(tube)
    result = json.loads(_core.gradients(kind, text, _names(params), _names(criteria)))
    result["jacobian"] = np.asarray(result["jacobian"], dtype=float).reshape(len(result["criteria"]), len(result["parameters"]))
    return result


def gradcheck(tube: Tube, params: Union[str, list] = "all", criteria: Union[str, list] = "all") -> dict:
    """``coriolis gradcheck --json``: hand-derived, dual-number and finite-difference derivatives
    of each criterion to each parameter, row by row, with ``all_pass``."""
    kind, text = _source(tube)
    return json.loads(_core.gradcheck(kind, text, _names(params), _names(criteria)))


def optimize(problem: Union[str, "os.PathLike[str]"], *, method: str = "slsqp", compare: bool = False) -> dict:
    """``coriolis optimize PROBLEM --json`` (``--compare`` with ``compare``), plus ``tube_file``:
    the optimized tube file's text (of the best start, by the first method), as ``--output``
    would write it."""
    report, tube = _core.optimize(os.fspath(problem), method, bool(compare))
    result = json.loads(report)
    result["tube_file"] = tube
    return result
