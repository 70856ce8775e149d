"""Benchmarks of the Python package (docs/performance.md): Controller.control per call, and
Spec.solve against `synth solve --no-code` run in the same process (its own entry point,
writing the gains file into a temporary folder), medians of repeated runs in one process.

    .venv/bin/python python/benches/controller.py
"""

import statistics
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

import arcsynth

ROOT = Path(__file__).resolve().parents[2]


def control_us(name: str, calls: int = 100_000, runs: int = 11) -> float:
    spec = arcsynth.Spec.load(ROOT / f"specs/{name}.toml")
    ctl = arcsynth.Controller(arcsynth.Design.load(ROOT / f"generated/gains/{name}.gains.toml", spec))
    eta, eta_r = np.array([0.05, 0.01, 0.1]), np.array([0.051, 0.011, 0.1])
    timeit.timeit(lambda: ctl.control(eta, eta_r), number=calls)  # warm-up
    times = [timeit.timeit(lambda: ctl.control(eta, eta_r), number=calls) / calls for _ in range(runs)]
    return statistics.median(times) * 1e6


def solve_ms(name: str, runs: int = 11) -> "tuple[float, float]":
    spec = arcsynth.Spec.load(ROOT / f"specs/{name}.toml")
    spec.solve()  # warm-up
    py = []
    for _ in range(runs):
        t = time.perf_counter()
        spec.solve()
        py.append(time.perf_counter() - t)
    cli = []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(runs):
            # synth solve in this process (the command line's own entry point), writing the
            # gains file into a temporary folder.
            t = time.perf_counter()
            code, _, err = arcsynth._arcsynth.run(
                ["solve", str(ROOT / f"specs/{name}.toml"), "--out", d, "--no-code"]
            )
            cli.append(time.perf_counter() - t)
            assert code == 0, err
    return statistics.median(py) * 1e3, statistics.median(cli) * 1e3


if __name__ == "__main__":
    for name in ["firmware_line", "firmware_line_pi"]:
        print(f"Controller.control ({name}): median {control_us(name):.3f} us per call")
    py, cli = solve_ms("paper_line")
    print(f"paper_line: Spec.solve median {py:.2f} ms, synth solve (in-process) median {cli:.2f} ms, ratio {py / cli:.2f}")
