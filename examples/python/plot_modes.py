"""Draw the Sultan-Hemp U-tube and its lowest modes with matplotlib (plan view and side view).

    python examples/python/plot_modes.py [OUTPUT.png]

Each mode's nodal displacements (`analyze(...)["modes"][j]["shape_m_per_sqrt_kg"]`, m/sqrt(kg):
at unit modal mass) are scaled to a tenth of the tube's size and added to the node positions.
"""

from __future__ import annotations

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import coriolis  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main(output: str = "utube_modes.png", modes: int = 4) -> None:
    result = coriolis.analyze(ROOT / "fixtures" / "sultan_hemp_utube.toml", modes=modes)
    x = result["node_positions_m"]
    size = float(abs(x - x[0]).max())
    figure, axes = plt.subplots(1, 2, figsize=(11, 5))
    for ax, (i, j), title in zip(axes, [(0, 1), (1, 2)], ["plan (x, y)", "side (y, z)"]):
        ax.plot(x[:, i], x[:, j], "k-o", lw=2, ms=3, label="tube at rest")
        for k, mode in enumerate(result["modes"]):
            u = mode["shape_m_per_sqrt_kg"]
            scaled = x + u * (0.1 * size / max(float(abs(u).max()), 1e-300))
            label = f"mode {k + 1}: {mode['omega_rad_s']:.0f} rad/s, {mode['kind']}"
            ax.plot(scaled[:, i], scaled[:, j], "-", lw=1.2, label=label)
        ax.set_title(title)
        ax.set_xlabel("m")
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=8, loc="lower center")
    figure.suptitle(f"Sultan-Hemp U-tube: omega = {result['omega_rad_s']:.1f} rad/s, z = {result['sensitivity_rad_s_per_kg']:.3e} rad s/kg")
    figure.savefig(output, dpi=120)
    print(f"written {output}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
