"""Solve fixtures/optimize_legs.toml with scipy's SLSQP on coriolis values and exact gradients.

The problem: lengthen both legs of the Sultan-Hemp U to raise the time lag z / omega, with the
outlet clamp fixed (both legs stay equal) and the centreline below y = 0.9 m. Its optimum is
known in closed form: the apex meets the box, legs of 0.9 - 0.15 = 0.75 m. The script reaches
it and compares with `coriolis optimize` (the command line's SLSQP on the same problem).

    python examples/python/scipy_slsqp.py
"""

from __future__ import annotations

import pathlib
import tomllib

import numpy as np
from scipy.optimize import minimize

import coriolis

ROOT = pathlib.Path(__file__).resolve().parents[2]
TUBE = ROOT / "fixtures" / "sultan_hemp_utube.toml"
PROBLEM = ROOT / "fixtures" / "optimize_legs.toml"
LEGS = ["segment.0.length", "segment.2.length"]  # m
CRITERIA = ["time_lag", "envelope.max.y", "outlet.y"]


def solve() -> np.ndarray:
    """The optimal leg lengths (m) found by scipy's SLSQP."""
    base = tomllib.loads(TUBE.read_text())

    def tube(x: np.ndarray) -> dict:
        t = dict(base, path=dict(base["path"], segment=[dict(s) for s in base["path"]["segment"]]))
        t["path"]["segment"][0]["length"] = float(x[0])
        t["path"]["segment"][2]["length"] = float(x[1])
        return t

    cache: dict = {}

    def evaluate(x: np.ndarray) -> tuple[dict, np.ndarray]:
        key = tuple(x)
        if key not in cache:
            g = coriolis.gradients(tube(x), params=LEGS, criteria=CRITERIA)
            values = coriolis.analyze(tube(x), modes=1)["criteria"]["by_name"]
            cache[key] = ({c: values[c] for c in CRITERIA}, g["jacobian"])
        return cache[key]

    x0 = np.array([0.45, 0.45])
    start, _ = evaluate(x0)
    scale = start["time_lag"]

    def objective(x):
        values, jacobian = evaluate(x)
        return -values["time_lag"] / scale, -jacobian[0] / scale

    constraints = [
        # 0.9 - envelope.max.y >= 0
        {"type": "ineq", "fun": lambda x: 0.9 - evaluate(x)[0]["envelope.max.y"], "jac": lambda x: -evaluate(x)[1][1]},
        # outlet.y == start (the outlet clamp stays where it is)
        {"type": "eq", "fun": lambda x: evaluate(x)[0]["outlet.y"] - start["outlet.y"], "jac": lambda x: evaluate(x)[1][2]},
    ]
    result = minimize(objective, x0, jac=True, bounds=[(0.3, 1.0)] * 2, constraints=constraints, method="SLSQP",
                      options={"ftol": 1e-12, "maxiter": 100})
    if not result.success:
        raise RuntimeError(f"SLSQP: {result.message}")
    return result.x


def main() -> None:
    legs = solve()
    cli = coriolis.optimize(PROBLEM)
    cli_legs = [v["final"] for v in cli["variables"]]
    print(f"scipy SLSQP on coriolis gradients: legs {legs[0]:.6f} m, {legs[1]:.6f} m")
    print(f"coriolis optimize (its own SLSQP):  legs {cli_legs[0]:.6f} m, {cli_legs[1]:.6f} m")
    print("closed form:                        legs 0.750000 m (the apex meets y = 0.9 m)")


if __name__ == "__main__":
    main()
