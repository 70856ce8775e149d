"""A sigma sweep: the paper's line task designed for several H-infinity levels
sigma1 = sigma2, each design simulated on the nonlinear plant with the spec's model error;
the worst margin of the independent check and the IAE plotted against sigma.

    .venv/bin/python examples/python/sigma_sweep.py OUT_DIR [SIGMA ...]

writes OUT_DIR/sigma_sweep.svg and prints one line per design.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402

import arcsynth  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def sweep(sigmas):
    base = arcsynth.Spec.load(ROOT / "specs/paper_line.toml")
    rows = []
    for s in sigmas:
        text = base.text.replace("sigma1 = 0.1", f"sigma1 = {s!r}").replace(
            "sigma2 = 0.1", f"sigma2 = {s!r}"
        )
        spec = arcsynth.Spec.from_toml(text, "paper_line.toml")
        design = spec.solve()
        run = spec.simulate(design)
        rows.append((s, design.certificate["margin"], run.iae))
        print(f"sigma = {s:g}: margin {design.certificate['margin']:.3e}, IAE {run.iae:.4f}")
    return rows


def plot(rows, out: Path) -> Path:
    sigma, margin, iae = zip(*rows)
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(5, 5))
    a.semilogx(sigma, margin, "o-")
    a.set_ylabel("worst margin")
    b.semilogx(sigma, iae, "s-")
    b.set_ylabel("IAE")
    b.set_xlabel("sigma1 = sigma2")
    fig.suptitle("paper_line: certified designs across sigma")
    fig.tight_layout()
    path = out / "sigma_sweep.svg"
    fig.savefig(path, metadata={"Date": None})  # no time stamp: the same bytes every run
    plt.close(fig)
    return path


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    sigmas = [float(v) for v in sys.argv[2:]] or [0.1, 0.2, 0.5, 1.0, 2.0]
    print(f"wrote {plot(sweep(sigmas), out)}")
