"""The Python package against the command line it wraps (run from the repository root, with
`target/release/synth` built: scripts/test does both)."""

import ctypes
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import arcsynth

ROOT = Path(__file__).resolve().parents[2]
SYNTH = ROOT / "target" / "release" / "synth"
# One section of three tendons (`Spec`); the arms given by [[section]] are `ArmSpec`s.
SHIPPED = sorted(
    p.stem for p in (ROOT / "specs").glob("*.toml") if "[[section]]" not in p.read_text()
)
SHIPPED_ARMS = sorted(
    p.stem for p in (ROOT / "specs").glob("*.toml") if "[[section]]" in p.read_text()
)


@pytest.fixture(autouse=True)
def at_root(monkeypatch):
    # The CLI's default paths (generated/gains/...) are relative to the repository.
    monkeypatch.chdir(ROOT)


def cli_json(*args, ok=(0,)):
    out = subprocess.run([str(SYNTH), *args], capture_output=True, text=True)
    assert out.returncode in ok, out.stderr
    return json.loads(out.stdout)


def spec_of(name):
    return arcsynth.Spec.load(f"specs/{name}.toml")


def test_spec_fields():
    spec = spec_of("paper_line")
    assert spec.name == "paper_line"
    assert spec.rules == 6
    assert spec.points.shape == (6, 3) and spec.points.dtype == np.float64
    assert spec.local_models.shape == (6, 3, 3)
    assert len(spec.design_sha256) == 64
    same = arcsynth.Spec.from_toml(spec.text, "copy.toml")
    assert same.design_sha256 == spec.design_sha256
    assert np.array_equal(same.points, spec.points)


@pytest.mark.parametrize("name", SHIPPED)
def test_check_is_synth_check(name):
    assert spec_of(name).check() == cli_json("check", f"specs/{name}.toml", "--json")


def test_solve_gives_the_shipped_gains_byte_for_byte(tmp_path):
    spec = spec_of("paper_line")
    design = spec.solve()
    assert design.certificate["status"] == "certified"
    assert design.path is None
    shipped = arcsynth.Design.load("generated/gains/paper_line.gains.toml", spec)
    assert np.array_equal(design.F, shipped.F) and np.array_equal(design.G, shipped.G)
    assert design.K.shape == (0, 3, 3)
    assert np.array_equal(design.X, shipped.X)
    written = design.write(tmp_path)
    assert written == tmp_path / "paper_line.gains.toml"
    assert written.read_bytes() == (ROOT / "generated/gains/paper_line.gains.toml").read_bytes()
    # Never over the spec: a spec saved where its gains file would go.
    odd = tmp_path / "odd"
    odd.mkdir()
    (odd / "paper_line.gains.toml").write_text(spec.text)
    there = arcsynth.Spec.load(odd / "paper_line.gains.toml")
    with pytest.raises(arcsynth.UsageError) as e:
        there.solve(out=odd)
    assert e.value.exit_code == 2
    assert (odd / "paper_line.gains.toml").read_text() == spec.text


def test_integral_designs_have_k():
    spec = spec_of("firmware_line_pi")
    d = arcsynth.Design.load("generated/gains/firmware_line_pi.gains.toml", spec)
    assert d.K.shape == (spec.rules, 3, 3) and d.X.shape == (6, 6)


def test_certify_is_synth_certify():
    spec = spec_of("paper_line")
    d = arcsynth.Design.load("generated/gains/paper_line.gains.toml", spec)
    got = spec.certify(d)
    want = cli_json(
        "certify", "specs/paper_line.toml", "--gains", "generated/gains/paper_line.gains.toml", "--json"
    )
    assert got == want and got["status"] == "certified" and got.certified
    # The paper's printed gains (with its F6 typo) are not certified: a result, not an error.
    printed = arcsynth.Design.load("specs/gains/paper_printed_line.gains.toml", spec)
    assert not spec.certify(printed).certified


@pytest.mark.parametrize("name", SHIPPED)
def test_simulate_is_synth_simulate(name):
    spec = spec_of(name)
    rate = ["--rate", "40"] if name.startswith("firmware") else []
    run = spec.simulate(rate=40.0 if rate else None)
    want = cli_json("simulate", f"specs/{name}.toml", "--json", *rate, ok=(0, 7))
    assert run.result == want
    assert run.iae == want["iae"] and run.final_error == want["final_error"]
    assert run.t.ndim == 1 and run.eta.shape == (len(run.t), 3) and run.u.shape == run.eta.shape
    assert run.t[0] == 0.0 and run.t[-1] == pytest.approx(want["t_end"])


def test_simulate_flags():
    spec = spec_of("firmware_line")
    run = spec.simulate(rate=40, model_error=0.0, mode_frequency=7, mode_damping=0.27)
    want = cli_json(
        "simulate", "specs/firmware_line.toml", "--json", "--rate", "40", "--model-error", "0",
        "--mode-frequency", "7", "--mode-damping", "0.27", ok=(0, 7),
    )
    assert run.result == want and run.left_workspace_at is not None


def test_errors_are_typed():
    with pytest.raises(arcsynth.FailureError):
        arcsynth.Spec.load("specs/no_such_spec.toml")
    text = spec_of("paper_line").text.replace("breaks = [-0.03, 0.03]", "breaks = [-0.03, 0.09]")
    with pytest.raises(arcsynth.SpecError) as e:
        arcsynth.Spec.from_toml(text, "bad.toml")
    assert e.value.exit_code == 3
    assert e.value.field == "fuzzy.y.breaks[1]" and e.value.path == "bad.toml"
    assert e.value.line == 30 and e.value.column == 18
    assert "strictly between" in e.value.errors[0]["message"]
    # A norm-bound model error no controller survives (docs/synthesis.md): infeasible.
    text = spec_of("paper_line").text.replace("certify_grid = 21", "model_error_bound = 0.6")
    with pytest.raises(arcsynth.InfeasibleError) as e:
        arcsynth.Spec.from_toml(text, "paper_line.toml").solve()
    assert e.value.exit_code == 4 and "model_error_bound" in str(e.value)
    # Gains for another spec.
    other = spec_of("paper_linear_ellipse")
    with pytest.raises(arcsynth.SpecError) as e:
        arcsynth.Design.load("generated/gains/paper_line.gains.toml", other)
    assert "spec_name" in str(e.value)
    assert issubclass(arcsynth.NotCertifiedError, arcsynth.ArcsynthError)


# The bad-spec classes of tests/tests/bad_specs.rs, as mutations of paper_line: the
# exception carries exactly the problems `synth check --json` reports.
BAD_SPECS = [
    ("[manipulator]", "[manipulator", None),
    ("d = 0.005\n", "d = 0.005\nradius = 0.005\n", "manipulator.radius"),
    ("sigma1 = 0.1", "sigma1 = \"small\"", "synthesis.sigma1"),
    ("sigma2 = 0.1\n", "sigma2 = inf\n", "synthesis.sigma2"),
    ("x = [0.015, 0.075]", "x = [0.075, 0.015]", "workspace.x"),
    ("values = [0.015, 0.075]", "values = [0.015, 0.09]", "fuzzy.x.values[1]"),
    ("d = 0.005\n", "d = 0.05\n", None),
    ("breaks = [-0.03, 0.03]", "breaks = [-0.03, -0.04]", "fuzzy.y.breaks[1]"),
    ("breaks = [0.045]", "breaks = [0.03, 0.06]", "fuzzy.x.breaks"),
    ("widths = [0.0045]", "widths = [-0.0045]", "fuzzy.x.widths[0]"),
    ("eps2 = 0.001", "eps2 = -0.001", "synthesis.eps2"),
    ("certify_grid = 21", "certify_grid = 1", "synthesis.certify_grid"),
    ('name = "paper_line"', 'name = "Paper Line"', "name"),
    ("{ from = 0.0, r = [1.0] }", "{ from = 1.0, r = [1.0] }", None),
]


@pytest.mark.parametrize("old,new,field", BAD_SPECS)
def test_bad_specs_raise_what_synth_check_reports(tmp_path, old, new, field):
    text = (ROOT / "specs/paper_line.toml").read_text()
    assert text.count(old) == 1, old
    path = tmp_path / "paper_line.toml"
    path.write_text(text.replace(old, new))
    with pytest.raises(arcsynth.SpecError) as e:
        arcsynth.Spec.load(path)
    want = cli_json("check", str(path), "--json", ok=(3,))
    assert e.value.errors == want["errors"] and e.value.path == want["file"]
    assert e.value.exit_code == 3
    if field is not None:
        assert field in [x["field"] for x in e.value.errors], e.value.errors


def test_bad_gains_raise_spec_errors(tmp_path):
    spec = spec_of("paper_line")
    text = (ROOT / "generated/gains/paper_line.gains.toml").read_text()
    cases = [
        ('spec_name = "paper_line"', 'spec_name = "other"', "design.spec_name"),
        ("spec_sha256 = ", "spec_sha256 = \"00ff\" #", "design.spec_sha256"),
        ("[[rule]]", "[[rule]]\nbogus = 1", "rule[0].bogus"),
    ]
    for old, new, field in cases:
        path = tmp_path / "g.gains.toml"
        path.write_text(text.replace(old, new, 1))
        with pytest.raises(arcsynth.SpecError) as e:
            arcsynth.Design.load(path, spec)
        assert e.value.exit_code == 3
        assert any(field in (x["field"] or "") for x in e.value.errors) or field in str(e.value), (
            field,
            e.value.errors,
        )
    with pytest.raises(arcsynth.FailureError):
        arcsynth.Design.load(tmp_path / "missing.gains.toml", spec)


def c_module(name, tmp_path):
    """generated/c/<name>.c as a shared library, through its contract."""
    lib = tmp_path / f"lib{name}.so"
    subprocess.run(
        ["gcc", "-std=c99", "-O1", "-ffp-contract=off", "-shared", "-fPIC",
         f"-I{ROOT}/generated/c", str(ROOT / f"generated/c/{name}.c"), "-o", str(lib)],
        check=True,
    )
    m = ctypes.CDLL(str(lib))
    assert ctypes.c_uint32.in_dll(m, f"{name}_real_size").value == 8
    return m


def test_controller_is_the_generated_f64_module(tmp_path):
    # firmware_line_pi: the f64 C module (its integrator and clamp included) against the
    # package's Controller, tick by tick.
    name = "firmware_line_pi"
    spec = spec_of(name)
    ctl = arcsynth.Controller(arcsynth.Design.load(f"generated/gains/{name}.gains.toml", spec))
    assert ctl.integral
    m = c_module(name, tmp_path)
    state = (ctypes.c_double * 3)()
    m.firmware_line_pi_state_init(state)
    vec = ctypes.c_double * 3
    rng = np.random.default_rng(7)
    box = np.array([[0.015, 0.075], [-0.075, 0.075], [0.015, 0.15]])
    worst = 0.0
    for k in range(10_000):
        eta = box[:, 0] + (box[:, 1] - box[:, 0]) * rng.random(3)
        eta_r = eta + rng.normal(0.0, 2e-3, 3)
        u = vec()
        code = m.firmware_line_pi_control(state, vec(*eta), vec(*eta_r), u)
        assert code == 0
        mine = ctl.control(eta, eta_r)
        scale = 1.0 + np.abs(mine)
        worst = max(worst, float(np.max(np.abs(np.array(u[:]) - mine) / scale)))
        assert np.allclose(np.array(state[:]), ctl.state, rtol=1e-9, atol=1e-12), k
    print(f"{name}: Controller vs the C module, 10,000 ticks: worst {worst:.2e}")
    assert worst <= 1e-12
    ctl.reset()
    assert not ctl.state.any()
    with pytest.raises(arcsynth.Fault) as e:
        ctl.control([float("nan"), 0.0, 0.0], [0.0, 0.0, 0.0])
    assert e.value.kind == "NonFiniteInput"
    with pytest.raises(arcsynth.Fault) as e:
        ctl.control([1.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert e.value.kind == "OutsideWorkspace"


def test_p_controller_clamps_as_the_module(tmp_path):
    spec = spec_of("firmware_line")
    ctl = arcsynth.Controller(arcsynth.Design.load("generated/gains/firmware_line.gains.toml", spec))
    u = ctl.control([0.075, 0.075, 0.15], [0.015, -0.075, 0.015])
    assert np.max(np.abs(u)) == 0.3


def test_import_time_version():
    assert arcsynth.__version__
    assert sys.version_info >= (3, 9)


def test_the_sigma_sweep_example(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples/python/sigma_sweep.py"), str(tmp_path), "0.1", "1.0"],
        capture_output=True, text=True, check=True,
    ).stdout
    lines = [l for l in out.splitlines() if l.startswith("sigma = ")]
    assert len(lines) == 2
    # sigma = 0.1 is the shipped paper_line design: its margin and IAE.
    shipped = arcsynth.Design.load("generated/gains/paper_line.gains.toml", spec_of("paper_line"))
    want = cli_json("simulate", "specs/paper_line.toml", "--json")
    assert f"margin {shipped.certificate['margin']:.3e}, IAE {want['iae']:.4f}" in lines[0]
    svg = (tmp_path / "sigma_sweep.svg").read_text()
    assert svg.startswith("<?xml") and "<svg" in svg


@pytest.mark.parametrize("name", ["firmware_line", "firmware_line_pi"])
def test_a_python_control_loop_is_synth_simulate(name):
    # The example's loop: the design's law from Python, called by the plant at 40 Hz.
    sys.path.insert(0, str(ROOT / "examples/python"))
    try:
        import control_loop_40hz
    finally:
        sys.path.pop(0)
    run = control_loop_40hz.main(name)
    want = cli_json("simulate", f"specs/{name}.toml", "--json", "--rate", "40")
    del want["controller"]
    got = dict(run.result)
    assert got.pop("controller") == "python"
    want.pop("spec", None)
    assert got == want


def test_a_python_controller_that_raises_stops_the_run():
    spec = spec_of("paper_line")

    def law(t, eta, eta_r):
        if t > 1.0:
            raise RuntimeError("sensor lost")
        return [0.0, 0.0, 0.0]

    with pytest.raises(RuntimeError, match="sensor lost"):
        spec.simulate(controller=law, rate=10.0)
    with pytest.raises(arcsynth.UsageError):
        spec.simulate(controller=law)


def test_a_proved_solve_reports_its_rounds():
    # firmware_line: counterexample-guided rounds until the proof covers the workspace.
    spec = spec_of("firmware_line")
    rounds = []
    design = spec.solve(progress=rounds.append)
    assert [r["round"] for r in rounds] == list(range(1, len(rounds) + 1))
    assert all(r["stage"] == "round" for r in rounds)
    assert rounds[-1]["proved_fraction"] == 1.0 and rounds[-1]["certified"]
    assert all(r["proved_fraction"] < 1.0 or not r["certified"] for r in rounds[:-1])
    # The same design as the shipped one, bit for bit.
    shipped = arcsynth.Design.load("generated/gains/firmware_line.gains.toml", spec)
    assert np.array_equal(design.F, shipped.F)
    print(f"firmware_line: {len(rounds)} rounds: {rounds}")
    # A solve without rounds reports none.
    none = []
    spec_of("paper_line").solve(progress=none.append)
    assert none == []


def test_ctrl_c_stops_a_solve_at_once():
    import _thread
    import threading
    import time

    spec = spec_of("firmware_line")
    files = [p for p in (ROOT / "generated").rglob("*") if p.is_file()]
    before = {p: p.stat().st_mtime_ns for p in files}
    fired = {}

    def interrupt():
        time.sleep(0.5)
        fired["t"] = time.perf_counter()
        _thread.interrupt_main()  # what Ctrl-C does: SIGINT's handler raises

    threading.Thread(target=interrupt).start()
    with pytest.raises(KeyboardInterrupt):
        spec.solve()
    waited = time.perf_counter() - fired["t"]
    print(f"KeyboardInterrupt {waited * 1e3:.0f} ms after Ctrl-C")
    assert waited < 1.0
    assert {p: p.stat().st_mtime_ns for p in files} == before


def test_an_arm_of_one_section_is_the_spec_s_manipulator():
    # The paper's section: J(eta) at every rule's operating point is the spec's local model.
    spec = arcsynth.Spec.load(ROOT / "specs" / "paper_line.toml")
    arm = arcsynth.Arm([(0.005, [90.0, 210.0, 330.0])])
    assert (arm.state_dim, arm.tendons) == (3, 3)
    for point, b in zip(spec.points, spec.local_models):
        assert np.allclose(arm.jacobian(point), b, rtol=0, atol=1e-12 * np.abs(b).max())


def test_two_sections_round_trip_and_the_jacobian():
    arm = arcsynth.Arm([(0.005, [90.0, 210.0, 330.0]), (0.004, [0.0, 120.0, 240.0])])
    m = np.array([[0.1, 0.4, -0.3], [0.08, -0.2, 0.6]])
    eta = arm.forward(m)
    assert eta.shape == (6,)
    assert np.allclose(arm.inverse(eta), m, rtol=0, atol=1e-12)
    # J C is d eta / d m: against central differences of the forward map.
    jc = arm.jacobian(eta) @ arm.routing
    h = 1e-6
    for k in range(6):
        dm = np.zeros(6)
        dm[k] = h
        fd = (arm.forward(m.ravel() + dm) - arm.forward(m.ravel() - dm)) / (2 * h)
        assert np.allclose(jc[:, k], fd, rtol=0, atol=1e-7 * np.abs(jc).max())
    # The second section's end in the frame of its base is its own arc's tip.
    assert np.allclose(arm.local_ends(eta)[1], arcsynth.Arm([(0.004, [0.0, 120.0, 240.0])]).forward(m[1]))


def test_four_tendons_command_in_the_range():
    arm = arcsynth.Arm([(0.005, [0.0, 90.0, 180.0, 270.0])])
    assert arm.routing.shape == (4, 3)
    u = arm.project([0.01, -0.02, 0.005, 0.03])
    assert abs(u[0] + u[2] - u[1] - u[3]) < 1e-17
    lengths = arm.tendon_lengths([0.02, 0.01, 0.09])
    assert abs(lengths[0] + lengths[2] - lengths[1] - lengths[3]) < 1e-15
    # The consistent basis: orthonormal, its commands consistent, and J R R' = J.
    r = arm.consistent_basis
    assert r.shape == (4, 3)
    assert np.allclose(r.T @ r, np.eye(3), rtol=0, atol=1e-12)
    assert np.allclose(r[0] + r[2] - r[1] - r[3], 0.0, rtol=0, atol=1e-15)
    j = arm.jacobian([0.02, 0.01, 0.09])
    assert np.allclose(j @ r @ r.T, j, rtol=0, atol=1e-12 * np.abs(j).max())
    # Its complement: one direction, (1, -1, 1, -1) / 2 up to sign, orthogonal to R.
    n = arm.inconsistent_basis
    assert n.shape == (1, 4)
    assert np.allclose(np.abs(n), 0.5, rtol=0, atol=1e-12)
    assert np.allclose(n @ r, 0.0, rtol=0, atol=1e-12)
    assert arcsynth.Arm([(0.005, [90.0, 210.0, 330.0])]).inconsistent_basis.shape == (0, 3)


def test_bad_arms_and_points_raise_usage_errors():
    with pytest.raises(arcsynth.UsageError, match="expected 3 to 8 tendons, found 2"):
        arcsynth.Arm([(0.005, [0.0, 90.0])])
    with pytest.raises(arcsynth.UsageError, match="do not determine the bending"):
        arcsynth.Arm([(0.005, [0.0, 360.0, 90.0])])
    with pytest.raises(arcsynth.UsageError, match="sections"):
        arcsynth.Arm([])
    arm = arcsynth.Arm([(0.005, [90.0, 210.0, 330.0])])
    with pytest.raises(arcsynth.UsageError, match="no constant-curvature arc"):
        arm.jacobian([0.0, 0.0, -0.1])
    with pytest.raises(arcsynth.UsageError, match="3 finite values"):
        arm.jacobian([0.0, 0.1])
    with pytest.raises(arcsynth.UsageError, match="finite"):
        arm.project([0.0, float("nan"), 0.0])


def test_check_reads_any_arm_as_synth_check_does(tmp_path):
    path = "examples/arms/two_section.toml"
    report = arcsynth.check(path)
    assert report == cli_json("check", path, "--json")
    assert report["rules"] == 36 and report["task_variables"] == 6 and report["tendons"] == 6
    # Every rule's operating point, mapped back by Arm, puts each section's end at one of
    # that section's operating values.
    arm = arcsynth.Arm([(0.005, [90.0, 210.0, 330.0]), (0.004, [30.0, 150.0, 270.0])])
    for model in report["local_models"]:
        ends = arm.local_ends(model["point"])
        for s, end in enumerate(ends):
            values = report["sections"][s]["operating_values"]
            for k in range(3):
                assert min(abs(end[k] - v) for v in values[k]) < 1e-12, (model, s, k)
    bad = tmp_path / "bad.toml"
    bad.write_text(Path(path).read_text().replace("[30.0, 150.0, 270.0]", "[30.0, 150.0]"))
    with pytest.raises(arcsynth.SpecError) as e:
        arcsynth.check(bad)
    assert e.value.field == "section[1].tendon_angles_deg"
    assert "expected 3 to 8 tendon angles, found 2" in e.value.errors[0]["message"]
    # Spec (solve, certify, simulate) takes one section of three tendons so far: Spec.load
    # refuses the arm; `synth solve` designs it.
    with pytest.raises(arcsynth.SpecError) as e:
        arcsynth.Spec.load(path)
    assert e.value.field == "section"
    # A spec of one section checks as Spec.check does.
    assert arcsynth.check("specs/paper_line.toml") == spec_of("paper_line").check()


@pytest.mark.parametrize("name", SHIPPED_ARMS)
def test_shipped_arm_designs_are_synth_s(name):
    """A shipped arm's spec and gains file read in Python hold what the command line reads:
    the shapes of the law in tendon space, the certificate, and the check of the law the
    module computes, which certifies as `synth certify` says."""
    spec = arcsynth.ArmSpec.load(f"specs/{name}.toml")
    design = arcsynth.ArmDesign.load(f"generated/gains/{name}.gains.toml", spec)
    rules, task = len(design.points), 3 * spec.sections
    assert design.F.shape == (rules, spec.tendons, task)
    assert design.G.shape == (rules, spec.tendons, task)
    assert np.array_equal(design.points, spec.points)
    cert = design.certificate
    assert cert["status"] == "certified"
    cli = cli_json("certify", f"specs/{name}.toml", "--gains", f"generated/gains/{name}.gains.toml", "--json")
    assert design.rendered_check()["margin"] == cli["rendered"]["margin"]
    assert design.to_toml() == (ROOT / f"generated/gains/{name}.gains.toml").read_text()


def test_arm_compare_is_synth_compare():
    """`ArmSpec.compare` runs what `synth compare --json` runs, number for number: the
    two-section arm ends its line at least 5 times closer than the closed-loop Jacobian
    controller under the spec's model error, and `model_error=0` runs the plain arm."""
    spec = arcsynth.ArmSpec.load("specs/two_section_line.toml")
    design = arcsynth.ArmDesign.load("generated/gains/two_section_line.gains.toml", spec)
    runs = spec.compare(design)
    cli = cli_json("compare", "specs/two_section_line.toml", "--json")["runs"]
    assert [r["controller"] for r in runs] == ["fuzzy", "jacobian-closed", "jacobian-open"]
    assert [r["final_error"] for r in runs] == [r["final_error"] for r in cli]
    assert runs[0]["final_error"] * 5 <= runs[1]["final_error"]
    plain = spec.compare(design, model_error=np.zeros((6, 6)))
    cli0 = cli_json("compare", "specs/two_section_line.toml", "--json", "--model-error", "0")["runs"]
    assert [r["final_error"] for r in plain] == [r["final_error"] for r in cli0]
    with pytest.raises(arcsynth.UsageError):
        spec.compare(design, model_error=np.ones((3, 3)))


def test_arm_compare_with_dynamics_and_trajectories(tmp_path):
    """`ArmSpec.compare` on an arm with its own dynamics is `synth compare --mode-frequency
    --mode-damping`, number for number (the shipped fast design thrown off by a 7-Hz mode);
    its trajectories are the rows `synth simulate --csv` writes, bit for bit; bad dynamics
    raise `UsageError`."""
    spec = arcsynth.ArmSpec.load("specs/two_section_line.toml")
    design = arcsynth.ArmDesign.load("generated/gains/two_section_line.gains.toml", spec)
    runs = spec.compare(design, mode_frequency=7, mode_damping=0.27, trajectory=True)
    flags = ("--mode-frequency", "7", "--mode-damping", "0.27")
    cli = cli_json("compare", "specs/two_section_line.toml", "--json", *flags)["runs"]
    for r, c in zip(runs, cli):
        assert (r["final_error"], r["iae"], r["max_error"]) == (c["final_error"], c["iae"], c["max_error"])
    assert runs[0]["max_error"] > 10 * cli_json(
        "compare", "specs/two_section_line.toml", "--json")["runs"][0]["max_error"]
    csv = tmp_path / "run.csv"
    cli_json("simulate", "specs/two_section_line.toml", "--json", *flags, "--csv", str(csv))
    header = csv.read_text().splitlines()[0].split(",")
    fuzzy = runs[0]
    assert fuzzy["columns"] == header
    assert fuzzy["trajectory"].shape == (fuzzy["ticks"], 1 + 12 + 12)
    assert np.array_equal(fuzzy["trajectory"], np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2))
    for bad in (dict(mode_frequency=7), dict(mode_frequency=7, mode_damping=0), dict(actuator_lag=-1)):
        with pytest.raises(arcsynth.UsageError):
            spec.compare(design, **bad)
    with pytest.raises(arcsynth.UsageError) as long:
        spec.compare(design, mode_frequency=1e4, mode_damping=10)
    assert "substeps" in str(long.value)


def test_arm_solve_and_errors(tmp_path):
    """`ArmSpec.solve` is `synth solve`'s work: the catheter's design is proved as the
    shipped file records (the same gains, bit for bit); a bad arm spec raises `SpecError`
    at its field and an arm's gains file for another spec is refused."""
    spec = arcsynth.ArmSpec.load("specs/catheter4.toml")
    solved = spec.solve()
    assert solved.path is None
    assert solved.certificate["proof"]["proved_fraction"] == 1.0
    shipped = arcsynth.ArmDesign.load("generated/gains/catheter4.gains.toml", spec)
    assert np.array_equal(solved.F, shipped.F)
    text = (ROOT / "specs/catheter4.toml").read_text().replace("d = 0.005", "d = -0.005")
    with pytest.raises(arcsynth.SpecError) as bad:
        arcsynth.ArmSpec.from_toml(text, "bad.toml")
    assert bad.value.field == "section[0].d"
    other = arcsynth.ArmSpec.load("specs/two_section_line.toml")
    with pytest.raises(arcsynth.SpecError) as wrong:
        arcsynth.ArmDesign.load("generated/gains/catheter4.gains.toml", other)
    assert wrong.value.field == "design.spec_name"
