"""The Python module against the command line: the same numbers, the same errors.

Run after `pip install .` (the module) and `cargo build --release` (the command line, whose
binary the tests call: target/release/coriolis, or $CORIOLIS_BIN).
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import coriolis

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "fixtures" / "sultan_hemp_utube.toml"
BIN = pathlib.Path(os.environ.get("CORIOLIS_BIN", ROOT / "target" / "release" / "coriolis"))


def cli(*args: str) -> dict:
    assert BIN.exists(), f"the command line is not built at {BIN}: run `cargo build --release` first"
    out = subprocess.run([str(BIN), *args], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_analyze_prints_the_cli_values():
    result = coriolis.analyze(FIXTURE)
    reference = cli("analyze", str(FIXTURE), "--json")
    assert result["omega_rad_s"] == reference["omega_rad_s"]
    assert result["sensitivity_rad_s_per_kg"] == reference["sensitivity_rad_s_per_kg"]
    assert set(reference) <= set(result), "every key of analyze --json"
    assert result["node_positions_m"].shape == (17, 3)
    assert np.allclose(result["node_positions_m"], [n["position_m"] for n in reference["nodes"]], rtol=0, atol=0)
    assert result["modes"][0]["shape_m_per_sqrt_kg"].shape == (17, 3)
    drive = result["drive_mode_shape"]
    assert drive.dtype == complex and drive.shape == (17, 3)
    # The phase of eq. (18) from the exported shape: theta = Im/Re at sensor 0 minus at sensor 1.
    axis = np.array(reference["sensors"]["direction"])
    n, m = reference["sensors"]["nodes"]
    motion = drive @ axis
    theta = motion[n].imag / motion[n].real - motion[m].imag / motion[m].real
    assert theta == pytest.approx(reference["phase_difference_rad"], rel=1e-9)


def test_a_tube_as_toml_text_or_dict_is_the_same_tube():
    text = FIXTURE.read_text()
    by_path = coriolis.analyze(str(FIXTURE))["omega_rad_s"]
    assert coriolis.analyze(text)["omega_rad_s"] == by_path
    assert coriolis.analyze(tomllib.loads(text))["omega_rad_s"] == by_path


def test_the_axial_model_is_a_tube_key(tmp_path):
    tube = tomllib.loads(FIXTURE.read_text())
    tube["model"] = {"axial": "flexible"}
    result = coriolis.analyze(tube)
    flexible = tmp_path / "flexible.toml"
    flexible.write_text(FIXTURE.read_text() + '\n[model]\naxial = "flexible"\n')
    reference = cli("analyze", str(flexible), "--json")
    assert result["model"] == {"axial": "flexible"} and result["dofs"] == 90
    assert [m["omega_rad_s"] for m in result["modes"]] == [m["omega_rad_s"] for m in reference["modes"]]
    assert result["modes"][1]["omega_rad_s"] < coriolis.analyze(FIXTURE)["modes"][1]["omega_rad_s"]
    tube["model"] = {"axial": "stretchy"}
    with pytest.raises(ValueError, match="model.axial"):
        coriolis.analyze(tube)


def test_accuracy_and_pressure_flow_mirror_the_flags():
    result = coriolis.analyze(FIXTURE, accuracy=True, pressure_flow=1.0)
    reference = cli("analyze", str(FIXTURE), "--json", "--accuracy", "--pressure-flow", "1")
    assert result["accuracy"] == reference["accuracy"]
    assert result["criteria"]["pressure_drop_pa"] == reference["criteria"]["pressure_drop_pa"]


def test_gradients_equal_analyze_gradients():
    g = coriolis.gradients(FIXTURE)
    reference = cli("analyze", str(FIXTURE), "--json", "--gradients")["gradients"]
    assert g["jacobian"].shape == (len(g["criteria"]), len(g["parameters"]))
    assert g["parameters"] == [row["parameter"] for row in reference]
    for j, row in enumerate(reference):
        for i, name in enumerate(g["criteria"]):
            assert g["jacobian"][i, j] == row["derivatives"][name], (row["parameter"], name)


def test_a_subset_of_gradients_is_the_same_subset():
    full = coriolis.gradients(FIXTURE)
    part = coriolis.gradients(FIXTURE, params=["node.8.y", "outer_diameter"], criteria="omega,z")
    for i, c in enumerate(part["criteria"]):
        for j, p in enumerate(part["parameters"]):
            assert part["jacobian"][i, j] == full["jacobian"][full["criteria"].index(c), full["parameters"].index(p)]


def test_gradcheck_passes_like_the_cli():
    check = coriolis.gradcheck(FIXTURE, params="outer_diameter,segment.1.radius,node.5.rot_z")
    reference = cli("gradcheck", str(FIXTURE), "--params", "outer_diameter,segment.1.radius,node.5.rot_z", "--json")
    assert check["all_pass"] and reference["all_pass"]
    assert [r["hand"] for r in check["rows"]] == [r["hand"] for r in reference["rows"]]


def test_optimize_reaches_the_cli_optimum_and_its_tube_file(tmp_path):
    problem = ROOT / "fixtures" / "optimize_legs.toml"
    result = coriolis.optimize(problem)
    reference = cli("optimize", str(problem), "--json", "--quiet")
    assert [v["final"] for v in result["variables"]] == [v["final"] for v in reference["variables"]]
    # The text --output writes, its header comment included (it was left out).
    written = tmp_path / "best.toml"
    subprocess.run([str(BIN), "optimize", str(problem), "--quiet", "--output", str(written)], capture_output=True, check=True)
    assert result["tube_file"].startswith("# Optimized by `coriolis optimize ")
    assert result["tube_file"] == written.read_text()
    reread = coriolis.analyze(result["tube_file"])
    assert reread["sensitivity_rad_s_per_kg"] == pytest.approx(result["final"]["sensitivity_rad_s_per_kg"], rel=1e-12)


def test_the_scipy_example_reaches_the_closed_form_optimum():
    sys.path.insert(0, str(ROOT / "examples" / "python"))
    import scipy_slsqp

    legs = scipy_slsqp.solve()
    assert legs == pytest.approx([0.75, 0.75], abs=1e-5)


@pytest.mark.parametrize(
    "change, key",
    [
        (("length = 0.45", "length = -0.45"), "path.segment[0].length"),
        (("density = 8027.0", "density = -1.0"), "material.density"),
        (("nodes = [2, 14]", "nodes = [2, 99]"), "sensors.nodes"),
    ],
)
def test_a_bad_tube_is_a_value_error_naming_the_key(change, key):
    text = FIXTURE.read_text().replace(*change, 1)
    with pytest.raises(ValueError, match=key.replace("[", r"\[").replace("]", r"\]")):
        coriolis.analyze(text)


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="modes"):
        coriolis.analyze(FIXTURE, modes=0)
    with pytest.raises(ValueError, match="parameter `node.99.x`"):
        coriolis.gradients(FIXTURE, params="node.99.x")
    with pytest.raises(ValueError, match="unknown criterion"):
        coriolis.gradcheck(FIXTURE, criteria="stiffness")
    with pytest.raises(ValueError, match="this tube has no wall_stress"):
        coriolis.gradcheck(FIXTURE, params="outer_diameter", criteria="wall_stress")
    with pytest.raises(ValueError, match="method"):
        coriolis.optimize(ROOT / "fixtures" / "optimize_legs.toml", method="newton")
    with pytest.raises(ValueError, match="cannot read"):
        coriolis.analyze("no_such_tube.toml")
    for call in [
        lambda: coriolis.analyze(FIXTURE, pressure_flow=0.0),
        lambda: coriolis.gradients(FIXTURE, pressure_flow=1e300),
    ]:
        # Named as the argument is, not as the command line's flag; not an analysis failure.
        with pytest.raises(ValueError, match=r"^pressure_flow: ") as error:
            call()
        assert "failed" not in str(error.value)
    # A NaN in a dictionary is named by its key (the JSON parser's column was).
    tube = tomllib.loads(FIXTURE.read_text())
    tube["path"]["segment"][0]["length"] = float("nan")
    with pytest.raises(ValueError, match=r"path\.segment\[0\]\.length: must be a finite number"):
        coriolis.analyze(tube)


def test_arguments_of_the_wrong_type_are_type_errors():
    """`accuracy="no"` turned the estimate on, `modes=2.7` listed 2 modes, `modes=-1` was an
    OverflowError: a wrong type is a TypeError naming the argument."""
    for call, name in [
        (lambda: coriolis.analyze(42), "tube"),
        (lambda: coriolis.analyze(FIXTURE, accuracy="no"), "accuracy"),
        (lambda: coriolis.analyze(FIXTURE, modes=2.7), "modes"),
        (lambda: coriolis.analyze(FIXTURE, modes=True), "modes"),
        (lambda: coriolis.gradients(FIXTURE, params=None), "params"),
        (lambda: coriolis.gradients(FIXTURE, params=[]), "params"),
        (lambda: coriolis.optimize(ROOT / "fixtures" / "optimize_legs.toml", compare="no"), "compare"),
    ]:
        with pytest.raises(TypeError, match=name):
            call()
    with pytest.raises(ValueError, match="modes"):
        coriolis.analyze(FIXTURE, modes=-1)
    # Beyond a machine integer: a ValueError naming it (a bare OverflowError named nothing).
    with pytest.raises(ValueError, match="modes: .* is too large"):
        coriolis.analyze(FIXTURE, modes=2**70)


def test_dictionaries_take_numpy_values_and_keep_every_bit(tmp_path):
    """numpy scalars and arrays in a tube dictionary are numbers (np.float32 was a TypeError
    naming no key), a float keeps its last bit (0.44999999999999996 became 0.45), and a path
    whose folder has an `=` is a path (it was read as TOML text)."""
    text = FIXTURE.read_text()
    tube = tomllib.loads(text)
    tube["path"]["start"] = np.array(tube["path"]["start"])
    tube["path"]["segment"][0]["elements"] = np.int64(2)
    tube["section"]["outer_diameter"] = np.float64(tube["section"]["outer_diameter"])
    assert coriolis.analyze(tube)["omega_rad_s"] == coriolis.analyze(FIXTURE)["omega_rad_s"]
    odd = text.replace("length = 0.45", "length = 0.44999999999999996", 1)
    as_dict = tomllib.loads(odd)
    assert coriolis.analyze(as_dict)["omega_rad_s"] == coriolis.analyze(odd)["omega_rad_s"]
    folder = tmp_path / "run=3"
    folder.mkdir()
    (folder / "tube.toml").write_text(text)
    assert coriolis.analyze(str(folder / "tube.toml"))["omega_rad_s"] == coriolis.analyze(FIXTURE)["omega_rad_s"]


def test_gradients_take_the_modes_and_the_pressure_flow():
    """`gradients` has `analyze --gradients`'s `--modes` and `--pressure-flow`: the pressure drop's
    rates at that flow (they were always at the tube's), and `mode.7.omega` with 8 modes."""
    g = coriolis.gradients(FIXTURE, "segment.0.length", "pressure_drop,mode.7.omega", modes=8, pressure_flow=1.0)
    expected = cli("analyze", str(FIXTURE), "--gradients", "--json", "--modes", "8", "--pressure-flow", "1")
    row = next(r for r in expected["gradients"] if r["parameter"] == "segment.0.length")
    assert g["jacobian"][0, 0] == row["derivatives"]["pressure_drop"]
    assert g["jacobian"][1, 0] == row["derivatives"]["mode.7.omega"]


def test_a_long_call_lets_other_threads_run():
    """A call runs without the GIL: another Python thread goes on meanwhile (a gradient check
    of the U held every other thread for its whole second)."""
    import threading
    import time

    done = threading.Event()
    worker = threading.Thread(target=lambda: (coriolis.gradcheck(FIXTURE), done.set()))
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    assert ticks > 20, f"the main thread ran {ticks} times during the check"


def test_an_interrupted_call_stops_its_computation():
    """Ctrl-C returns at once and stops the computation: its thread ends within a parameter's
    check (it went on for the whole check in the background, a minute of this one)."""
    import _thread
    import threading
    import time

    fine = tomllib.loads(FIXTURE.read_text())
    counts = [16, 96, 16]
    for segment, count in zip(fine["path"]["segment"], counts):
        segment["elements"] = count
    fine["sensors"]["nodes"] = [16, 112]
    threads = lambda: len(os.listdir("/proc/self/task"))
    before = threads()
    threading.Timer(0.5, _thread.interrupt_main).start()
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        coriolis.gradcheck(fine)
    assert time.monotonic() - started < 5.0, "the interrupt did not return at once"
    deadline = time.monotonic() + 5.0
    while threads() > before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert threads() == before, "the interrupted computation's thread is still running"


def test_the_modes_example_draws(tmp_path):
    pytest.importorskip("matplotlib")
    sys.path.insert(0, str(ROOT / "examples" / "python"))
    import plot_modes

    output = tmp_path / "modes.png"
    plot_modes.main(str(output))
    assert output.stat().st_size > 10_000


def test_sweep_mirrors_the_cli():
    py = coriolis.sweep(FIXTURE, "outer_diameter", steps=3)
    assert py["points"] == cli("sweep", str(FIXTURE), "--param", "outer_diameter", "--steps", "3", "--json")["points"]
    # The default first end is taken in short of the wall's edge, and said.
    assert py["points"][0]["factor"] == 0.93631 and "from_ 0.9" in py["notes"][0]
    # The command line's JSON holds its notes too, in its own words.
    notes = cli("sweep", str(FIXTURE), "--param", "outer_diameter", "--steps", "3", "--json")["notes"]
    assert notes == [py["notes"][0].replace("from_", "--from")]
    assert py["columns"]["omega_rad_s"].shape == (3,)
    # A parameter at 0 by its values, as `--absolute`.
    rolled = coriolis.sweep(FIXTURE, "segment.1.roll", from_=-0.1, to=0.1, steps=3, absolute=True)
    args = ("sweep", str(FIXTURE), "--param", "segment.1.roll", "--absolute", "--from", "-0.1", "--to", "0.1")
    assert rolled["points"] == cli(*args, "--steps", "3", "--json")["points"]
    assert list(rolled["columns"]["value"]) == [-0.1, 0.0, 0.1] and "factor" not in rolled["points"][0]
    # With the hint in Python's words (the command line's named --absolute).
    with pytest.raises(ValueError, match=r"nominal value is 0.*absolute=True, from_=A, to=B \(in rad\)"):
        coriolis.sweep(FIXTURE, "segment.1.roll")
    with pytest.raises(ValueError, match="absolute needs"):
        coriolis.sweep(FIXTURE, "segment.1.roll", from_=-0.1, absolute=True)
    with pytest.raises(TypeError, match="from_"):
        coriolis.sweep(FIXTURE, "outer_diameter", from_="0.9")
