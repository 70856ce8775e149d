"""A 40-Hz control loop written in Python: the certified firmware_line design's law
(``arcsynth.Controller``, the generated module's law in f64) called by the project's plant
every 25 ms, with the spec's model error. It prints the indices ``synth simulate
specs/firmware_line.toml --rate 40`` prints, and they are the same numbers.

    .venv/bin/python examples/python/control_loop_40hz.py [SPEC_NAME]
"""

import sys
from pathlib import Path

import arcsynth

ROOT = Path(__file__).resolve().parents[2]


def main(name: str = "firmware_line") -> "arcsynth.Run":
    spec = arcsynth.Spec.load(ROOT / f"specs/{name}.toml")
    design = arcsynth.Design.load(ROOT / f"generated/gains/{name}.gains.toml", spec)
    ctl = arcsynth.Controller(design)
    ticks = []

    def law(t, eta, eta_r):
        # One firmware tick: the measured tip and the reference in, tendon speeds out.
        ticks.append(t)
        return ctl.control(eta, eta_r)

    run = spec.simulate(controller=law, rate=40.0)
    print(
        f"{name} at 40 Hz from Python: {len(ticks)} ticks; IAE {run.iae:.4f}, ITAE {run.itae:.4f}, "
        f"IAV {run.iav:.4f}; final error {run.final_error:.3e} m, largest error "
        f"{run.max_error:.3e} m, largest tendon speed {run.max_tendon_speed:.3e} m/s"
    )
    return run


if __name__ == "__main__":
    main(*sys.argv[1:2])
