"""arcsynth from Python: certified fuzzy-model-based kinematic controllers for continuum robots.

A thin layer over arcsynth's Rust library (the ``_arcsynth`` extension): every operation is
the command line's own code, run in this process, so a result here is the one ``synth``
gives. Arrays are NumPy arrays (float64). Errors are exceptions, one class per exit code of
``synth`` (``SpecError`` for an invalid spec or gains file, ``InfeasibleError``,
``NotCertifiedError``, ...), all subclasses of ``ArcsynthError``. See docs/python.md.

    >>> import arcsynth
    >>> spec = arcsynth.Spec.load("specs/paper_line.toml")
    >>> design = spec.solve()
    >>> design.certificate["status"]
    'certified'
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _arcsynth

__all__ = [
    "ArcsynthError",
    "FailureError",
    "UsageError",
    "SpecError",
    "InfeasibleError",
    "SolverError",
    "NotCertifiedError",
    "SimulationStoppedError",
    "Fault",
    "Spec",
    "Design",
    "Certificate",
    "Run",
    "Controller",
    "Arm",
    "ArmSpec",
    "ArmDesign",
    "check",
    "__version__",
]

__version__: str = _arcsynth.__version__

PathLike = Union[str, "os.PathLike[str]"]


class ArcsynthError(Exception):
    """An arcsynth failure; ``exit_code`` is what ``synth`` would exit with."""

    exit_code: int = 1

    def __init__(self, message: str, exit_code: Optional[int] = None) -> None:
        super().__init__(message)
        self.message = message
        if exit_code is not None:
            self.exit_code = exit_code


class FailureError(ArcsynthError):
    """Exit 1: an I/O or internal failure (an unreadable input, a failed write)."""

    exit_code = 1


class UsageError(ArcsynthError):
    """Exit 2: a bad argument, or a write over an input."""

    exit_code = 2


class SpecError(ArcsynthError):
    """Exit 3: an invalid spec or gains file, or work too large for the machine.

    ``errors`` lists every problem as a dict with ``field``, ``line``, ``column`` (1-based,
    ``None`` where the problem has no place in the file) and ``message``; ``path``,
    ``field``, ``line``, ``column`` are the first one's.
    """

    exit_code = 3

    def __init__(self, message: str, details: Optional[Dict[str, Any]] = None) -> None:
        super().__init__(message)
        details = details or {}
        self.path: Optional[str] = details.get("file")
        self.errors: List[Dict[str, Any]] = details.get("errors", [])
        first = self.errors[0] if self.errors else {}
        self.field: Optional[str] = first.get("field")
        self.line: Optional[int] = first.get("line")
        self.column: Optional[int] = first.get("column")


class InfeasibleError(ArcsynthError):
    """Exit 4: Theorem 1's LMIs (with the spec's conditions) have no solution."""

    exit_code = 4


class SolverError(ArcsynthError):
    """Exit 5: the solver ran into numerical trouble."""

    exit_code = 5


class NotCertifiedError(ArcsynthError):
    """Exit 6: the independent check or the proof rejects the design."""

    exit_code = 6


class SimulationStoppedError(ArcsynthError):
    """Exit 7: a simulation stopped before its end (``Run.stopped`` says why)."""

    exit_code = 7


class Fault(ArcsynthError):
    """A fault of the generated module's law: ``kind`` is its name (``NonFiniteInput``,
    ``OutsideWorkspace``)."""

    exit_code = 2

    def __init__(self, message: str, kind: str) -> None:
        super().__init__(message)
        self.kind = kind


_BY_CODE = {
    1: FailureError,
    2: UsageError,
    3: SpecError,
    4: InfeasibleError,
    5: SolverError,
    6: NotCertifiedError,
    7: SimulationStoppedError,
}


def _typed(code: int, message: str, details: Optional[str]) -> ArcsynthError:
    parsed = json.loads(details) if details else None
    if isinstance(parsed, str):
        return Fault(message, parsed)
    cls = _BY_CODE.get(code, ArcsynthError)
    if cls is SpecError:
        return SpecError(message, parsed if isinstance(parsed, dict) else None)
    return cls(message, code)


def _call(f: Any, *args: Any, **kwargs: Any) -> Any:
    try:
        return f(*args, **kwargs)
    except _arcsynth.NativeError as e:
        raise _typed(*e.args) from None


def _run(args: Sequence[str]) -> "tuple[int, str, str]":
    return _arcsynth.run([str(a) for a in args])


def _json_or_raise(args: Sequence[str], ok: Sequence[int] = (0,)) -> Any:
    code, out, err = _run(args)
    if code not in ok:
        message = err.strip() or out.strip()
        cls = _BY_CODE.get(code, ArcsynthError)
        raise cls(message, code) if cls is not SpecError else SpecError(message)
    return json.loads(out)


def check(path: PathLike) -> Dict[str, Any]:
    """What ``synth check --json`` prints for the spec at ``path``, as Python objects: a spec
    of one section, or of any arm (``[[section]]``, specs/README.md "Any arm": the arm, its
    fuzzy model, the fidelity and the budget of a solve; ``ArmSpec`` reads it). An invalid
    spec raises ``SpecError`` with every problem ``synth check`` reports."""
    code, out, err = _run(["check", os.fspath(path), "--json"])
    if code == SpecError.exit_code:
        details = json.loads(out) if out.strip() else None
        raise SpecError(err.strip(), details if isinstance(details, dict) else None)
    if code != 0:
        raise _BY_CODE.get(code, ArcsynthError)(err.strip() or out.strip(), code)
    result: Dict[str, Any] = json.loads(out)
    return result


class Spec:
    """A validated task spec (specs/README.md): ``Spec.load(path)`` or
    ``Spec.from_toml(text, name)``."""

    def __init__(self, native: Any) -> None:
        self._native = native

    @staticmethod
    def load(path: PathLike) -> "Spec":
        """Reads and validates the spec at ``path``; ``SpecError`` names every problem."""
        return Spec(_call(_arcsynth.Spec.load, os.fspath(path)))

    @staticmethod
    def from_toml(text: str, name: str = "spec.toml") -> "Spec":
        """Validates spec text; ``name`` stands for its file in errors."""
        return Spec(_call(_arcsynth.Spec.parse, text, name))

    @property
    def name(self) -> str:
        """The spec's ``name``: its module's name."""
        return self._native.name

    @property
    def path(self) -> Path:
        """The file it was read from (or the name given to ``from_toml``)."""
        return Path(self._native.path)

    @property
    def text(self) -> str:
        """The spec's TOML text."""
        return self._native.text

    @property
    def design_sha256(self) -> str:
        """The hash of what the design depends on (specs/README.md)."""
        return self._native.design_sha256

    @property
    def rules(self) -> int:
        """The number of rules."""
        return len(self._native.points)

    @property
    def points(self) -> np.ndarray:
        """The operating points ``eta_j`` (m), ``rules x 3``."""
        return np.array(self._native.points, dtype=np.float64)

    @property
    def local_models(self) -> np.ndarray:
        """The local models ``B_j = J(eta_j)``, ``rules x 3 x 3``."""
        return np.array(self._native.local_models, dtype=np.float64)

    def _on_disk(self, folder: str) -> str:
        """The spec's path, or a copy in ``folder`` for a spec not read from a file."""
        if self.path.is_file() and self.path.read_text() == self.text:
            return os.fspath(self.path)
        copy = os.path.join(folder, self.path.name or "spec.toml")
        Path(copy).write_text(self.text)
        return copy

    def check(self) -> Dict[str, Any]:
        """What ``synth check --json`` prints, as Python objects."""
        with tempfile.TemporaryDirectory() as d:
            return _json_or_raise(["check", self._on_disk(d), "--json"])

    def solve(
        self,
        out: Optional[PathLike] = None,
        code: Optional[PathLike] = None,
        c: Optional[PathLike] = None,
        progress: Optional[Callable[[Dict[str, Any]], None]] = None,
    ) -> "Design":
        """``synth solve``'s work: the certified design; with ``out`` also written there
        (the module to ``code``, the C module to ``c``), as ``synth solve`` writes it.

        ``progress(event)`` is called after each round of a ``robust = "proved"`` solve with
        ``{"stage": "round", "round", "proved_fraction", "certified", "points_added",
        "proof_time_s"}``. Ctrl-C raises ``KeyboardInterrupt`` at once; nothing is written."""
        design = Design(_call(self._native.solve, progress), self)
        if out is not None:
            design.write(out, code=code, c=c)
        return design

    def certify(
        self, design: "Design", prove: bool = False, grid: Optional[int] = None
    ) -> "Certificate":
        """``synth certify --json`` of ``design``'s gains, judged against this spec's levels:
        a ``Certificate`` whose ``certified`` is ``False`` (not an exception) when the gains
        do not carry it."""
        with tempfile.TemporaryDirectory() as d:
            args = ["certify", self._on_disk(d), "--gains", design._on_disk(d), "--json"]
            if prove:
                args.append("--prove")
            if grid is not None:
                args += ["--grid", str(grid)]
            return Certificate(_json_or_raise(args, ok=(0, 6)))

    def simulate(
        self,
        design: Optional["Design"] = None,
        controller: str = "fuzzy",
        rate: Optional[float] = None,
        model_error: Optional[Union[float, Sequence[float]]] = None,
        **imperfections: Any,
    ) -> "Run":
        """``synth simulate --json`` (and ``--csv`` for the trajectory) of ``design``
        (default: the spec's shipped gains file): ``rate`` in Hz, ``model_error`` one value
        or nine; the imperfections and the arm's dynamics by their flag names
        (``noise=1e-4``, ``latency=0.01``, ``max_speed=0.2``, ``mode_frequency=7``, ...).

        ``controller`` may also be a Python function ``law(t, eta, eta_r) -> u`` (tendon
        speeds, m/s): the spec's plant then calls it once per tick at ``rate`` Hz (needed),
        with the spec's own ``[simulation]``; an exception it raises stops the run and is
        raised here. Such a run records no trajectory."""
        if callable(controller):
            if rate is None or design is not None or model_error is not None or imperfections:
                raise UsageError(
                    "a Python controller runs at a rate on the spec's own [simulation]: give "
                    "rate=HZ and no design, model_error or flags"
                )
            text = _call(_arcsynth.simulate_law, self._native, controller, float(rate))
            return Run(json.loads(text), np.empty((0, 13)))
        with tempfile.TemporaryDirectory() as d:
            csv = os.path.join(d, "run.csv")
            args = ["simulate", self._on_disk(d), "--json", "--csv", csv]
            args += ["--controller", controller]
            if design is not None:
                args += ["--gains", design._on_disk(d)]
            if rate is not None:
                args += ["--rate", repr(float(rate))]
            if model_error is not None:
                args += ["--model-error", _values(model_error)]
            for key, value in imperfections.items():
                flag = "--" + key.replace("_", "-")
                if value is True:
                    args.append(flag)  # a switch: no_dynamics=True
                elif value is not False and value is not None:
                    args += [flag, _values(value)]
            result = _json_or_raise(args, ok=(0, 7))
            return Run(result, np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2))


_array = np.array


class Certificate(dict):  # type: ignore[type-arg]
    """What ``synth certify --json`` prints (``status``, ``margin``, ``worst``, ``X``, the grid,
    proof and rendered reports), as a dict."""

    @property
    def certified(self) -> bool:
        """Whether the gains carry the certificate for the spec's levels."""
        return self.get("status") == "certified"


def _values(v: Union[float, Sequence[float]]) -> str:
    if isinstance(v, (int, float)):
        return repr(float(v))
    return ",".join(repr(float(x)) for x in v)


class Design:
    """A design: the gains of a spec (``Spec.solve()`` or ``Design.load(path, spec)``)."""

    def __init__(self, native: Any, spec: Spec) -> None:
        self._native = native
        self.spec = spec

    @staticmethod
    def load(path: PathLike, spec: Spec) -> "Design":
        """The gains file at ``path``, checked against ``spec`` (name, hash, rules)."""
        return Design(_call(_arcsynth.Design.load, os.fspath(path), spec._native), spec)

    @property
    def path(self) -> Optional[Path]:
        """Where the design was read from; ``None`` for one solved and not written."""
        p = self._native.path
        return Path(p) if p is not None else None

    @property
    def F(self) -> np.ndarray:
        """``F_j``, ``rules x 3 x 3``."""
        return np.array(self._native.F, dtype=np.float64)

    @property
    def G(self) -> np.ndarray:
        """``G_j``, ``rules x 3 x 3``."""
        return np.array(self._native.G, dtype=np.float64)

    @property
    def K(self) -> np.ndarray:
        """``K_j`` of an integral design, ``rules x 3 x 3`` (``0 x 3 x 3`` otherwise)."""
        return np.array(self._native.K, dtype=np.float64).reshape(-1, 3, 3)

    @property
    def L(self) -> np.ndarray:
        """``L_j`` of a design with feedforward, ``rules x 3 x m`` (``0 x 3 x 0`` otherwise)."""
        rows = self._native.L
        if not rows:
            return np.zeros((0, 3, 0), dtype=np.float64)
        return np.array(rows, dtype=np.float64)

    @property
    def points(self) -> np.ndarray:
        """The rules' operating points, ``rules x 3``."""
        return np.array(self._native.points, dtype=np.float64)

    @property
    def certificate(self) -> Optional[Dict[str, Any]]:
        """``[certificate]`` of the gains file: status, margins, grid and proof reports, the
        rendered check, ``X``; ``None`` for a file without one."""
        text = _call(self._native.certificate_json)
        return json.loads(text) if text is not None else None

    @property
    def X(self) -> Optional[np.ndarray]:
        """The Lyapunov matrix ``X`` of the certificate."""
        c = self.certificate
        return np.array(c["X"], dtype=np.float64) if c is not None else None

    def to_toml(self) -> str:
        """The gains file's text, as ``synth solve`` writes it."""
        return _call(self._native.to_toml)

    def write(
        self, out: PathLike, code: Optional[PathLike] = None, c: Optional[PathLike] = None
    ) -> Path:
        """Writes the gains file to the folder ``out`` (the module and ``lib.rs`` to ``code``,
        the C module to ``c``) as ``synth solve`` does; returns the gains file's path."""
        opt = lambda p: os.fspath(p) if p is not None else None  # noqa: E731
        return Path(_call(self._native.write, os.fspath(out), opt(code), opt(c)))

    def _on_disk(self, folder: str) -> str:
        if self.path is not None:
            return os.fspath(self.path)
        copy = os.path.join(folder, f"{self.spec.name}.gains.toml")
        Path(copy).write_text(self.to_toml())
        return copy


class Run:
    """One simulated run: the indices of ``synth simulate --json`` and the trajectory."""

    def __init__(self, result: Dict[str, Any], samples: np.ndarray) -> None:
        self.result = result
        self.t: np.ndarray = samples[:, 0]
        self.eta: np.ndarray = samples[:, 1:4]
        self.eta_r: np.ndarray = samples[:, 4:7]
        self.u: np.ndarray = samples[:, 7:10]
        self.u_dot: np.ndarray = samples[:, 10:13]

    def __getattr__(self, key: str) -> Any:
        # iae, itae, iav, final_error, max_error, max_tendon_speed, left_workspace_at,
        # stopped, ... as synth simulate --json names them.
        try:
            return self.__dict__["result"][key]
        except KeyError:
            raise AttributeError(key) from None


class Controller:
    """A design's law as the generated module evaluates it, in f64: ``control(eta, eta_r)``
    gives the tendon speeds (m/s) of eq. (29), clamped to the spec's tendon-speed limit; an
    integral design keeps its integrator (``state``, ``reset()``) and advances it by one
    control period per call. Faults of the module are ``Fault`` exceptions."""

    def __init__(self, design: Design) -> None:
        self._native = _arcsynth.Controller(design._native)

    @property
    def integral(self) -> bool:
        """Whether the law has integral action."""
        return self._native.integral

    @property
    def state(self) -> np.ndarray:
        """The integrator ``z`` (m s)."""
        return np.array(self._native.state, dtype=np.float64)

    def reset(self) -> None:
        """The integrator back to zero."""
        self._native.reset()

    def control(
        self,
        eta: Sequence[float],
        eta_r: Sequence[float],
        r: Optional[Sequence[float]] = None,
    ) -> np.ndarray:
        """The tendon speeds for the measured tip ``eta`` and the reference ``eta_r`` (m).

        A design with feedforward (``synthesis.feedforward``) also needs the reference
        input ``r`` (one entry per column of ``B_r``); one without ignores it.
        """
        # The hot path of a control loop: no copies beyond the argument extraction.
        try:
            return _array(self._native.control(eta, eta_r, r))
        except _arcsynth.NativeError as e:
            raise _typed(*e.args) from None


def _floats(v: Any) -> List[float]:
    return [float(x) for x in np.asarray(v, dtype=np.float64).ravel()]


class Arm:
    """An arm of 1 to 3 constant-curvature sections, each moved by 3 to 8 tendons
    (docs/kinematics.md): ``Arm([(d, [angles in degrees]), ...])``, sections from the base
    outwards. The state ``eta`` stacks every section's end in the base frame (3 S values);
    bending coordinates ``m`` are one ``(l, a, b)`` per section. The kinematics only: an
    arm's spec, designs and runs are ``ArmSpec`` and ``ArmDesign``. A bad arm, an input of
    the wrong size and a point no arc reaches raise ``UsageError``."""

    def __init__(self, sections: Sequence[Any]) -> None:
        spec = [(float(d), [float(a) for a in angles]) for d, angles in sections]
        self._native = _call(_arcsynth.Arm, spec)

    @property
    def state_dim(self) -> int:
        """``3 S``."""
        return self._native.state_dim

    @property
    def tendons(self) -> int:
        """Tendons in all, in section order."""
        return self._native.tendons

    @property
    def routing(self) -> np.ndarray:
        """The routing matrix ``C`` (tendons x 3 S): tendon lengths ``= C m`` (eq. K2)."""
        return _array(self._native.routing, dtype=np.float64)

    @property
    def consistent_basis(self) -> np.ndarray:
        """``R`` (tendons x 3 S): orthonormal columns spanning the range of ``C``; every
        ``R v`` is a consistent command and ``J R R' = J`` (docs/kinematics.md, "Commands in
        the range of C")."""
        return _array(self._native.consistent_basis, dtype=np.float64)

    @property
    def inconsistent_basis(self) -> np.ndarray:
        """``N`` ((tendons - 3 S) x tendons, one row per direction): an orthonormal basis of
        the commands no arm can follow, orthogonal to every column of ``R``; ``u - N' N u``
        is ``u``'s consistent part, as a generated module removes it (docs/controller.md,
        "Any arm's module"). No rows with three tendons a section."""
        n = self._native.inconsistent_basis
        return np.asarray(n, dtype=np.float64).reshape(len(n), self.tendons)

    def forward(self, m: Any) -> np.ndarray:
        """``eta`` from bending coordinates (eq. K1)."""
        rows = np.asarray(m, dtype=np.float64).reshape(-1, 3).tolist()
        return _array(_call(self._native.forward, rows), dtype=np.float64)

    def inverse(self, eta: Any) -> np.ndarray:
        """The bending coordinates (S x 3) that put every section's end at ``eta``."""
        return _array(_call(self._native.inverse, _floats(eta)), dtype=np.float64)

    def local_ends(self, eta: Any) -> np.ndarray:
        """Every section's end in the frame of its base (S x 3): what its memberships act on."""
        return _array(_call(self._native.local_ends, _floats(eta)), dtype=np.float64)

    def jacobian(self, eta: Any) -> np.ndarray:
        """``J(eta) = (d eta / d m) C^+`` (3 S x tendons), eq. K3."""
        return _array(_call(self._native.jacobian, _floats(eta)), dtype=np.float64)

    def tendon_lengths(self, eta: Any) -> np.ndarray:
        """The tendon lengths (m) that put every section's end at ``eta``."""
        return _array(_call(self._native.tendon_lengths, _floats(eta)), dtype=np.float64)

    def project(self, u: Any) -> np.ndarray:
        """``u`` projected onto the range of ``C``: the consistent command nearest ``u``."""
        return _array(_call(self._native.project, _floats(u)), dtype=np.float64)


class ArmSpec:
    """A validated spec of any arm, given by ``[[section]]`` (specs/README.md, "Any arm"):
    ``ArmSpec.load(path)`` or ``ArmSpec.from_toml(text, name)``. ``SpecError`` names every
    problem, located in the file."""

    def __init__(self, native: Any) -> None:
        self._native = native

    @staticmethod
    def load(path: PathLike) -> "ArmSpec":
        """Reads and validates the arm spec at ``path``."""
        return ArmSpec(_call(_arcsynth.ArmSpec.load, os.fspath(path)))

    @staticmethod
    def from_toml(text: str, name: PathLike = "<text>") -> "ArmSpec":
        """Validates arm spec text; ``name`` stands for its file in errors."""
        return ArmSpec(_call(_arcsynth.ArmSpec.parse, text, os.fspath(name)))

    @property
    def name(self) -> str:
        """The spec's name (its module's name)."""
        return self._native.name

    @property
    def path(self) -> Path:
        """The file it was read from."""
        return Path(self._native.path)

    @property
    def design_sha256(self) -> str:
        """The design hash its gains files carry."""
        return self._native.design_sha256

    @property
    def sections(self) -> int:
        """Sections ``S``."""
        return self._native.sections

    @property
    def tendons(self) -> int:
        """Tendons in all, sections in order."""
        return self._native.tendons

    @property
    def points(self) -> np.ndarray:
        """The operating points ``eta_j`` (rules x 3 S)."""
        return _array(self._native.points, dtype=np.float64)

    def solve(self) -> "ArmDesign":
        """``synth solve``'s work, nothing written: the design in tendon space, certified
        as its gains file holds it (and proved where the spec asks). ``InfeasibleError``,
        ``NotCertifiedError`` and the others as ``synth solve`` exits. To write the files,
        ``run(["solve", path])``."""
        return ArmDesign(_call(self._native.solve), self)

    def compare(
        self,
        design: "ArmDesign",
        model_error: Optional[Any] = None,
        mode_frequency: Optional[float] = None,
        mode_damping: Optional[float] = None,
        actuator_lag: Optional[float] = None,
        trajectory: bool = False,
    ) -> List[Dict[str, Any]]:
        """``synth compare``'s runs under the spec's ``[simulation]``: one dict per law
        (``controller``: ``"fuzzy"``, ``"jacobian-closed"``, ``"jacobian-open"``;
        ``final_error``, ``max_error``, ``iae``, ``max_speed``, ``max_inconsistent``,
        ``ticks``, ``stopped``). ``model_error`` (3 S x 3 S, the law's rates) replaces the
        spec's; ``np.zeros`` or ``[]`` runs the arm's own kinematics. ``mode_frequency``
        (Hz) with ``mode_damping``, and ``actuator_lag`` (s), replace the spec's
        ``[simulation.dynamics]`` (docs/dynamics.md, "An arm of several sections"), as the
        flags of the same names do.
        With ``trajectory``, each dict also has ``trajectory``, an array of one row per
        control tick (evenly thinned past 65,536), and ``columns``, the names of its
        columns as ``synth simulate --csv`` writes them."""
        d = None
        if model_error is not None:
            m = np.asarray(model_error, dtype=np.float64)
            if m.size and m.ndim != 2:
                raise UsageError(f"model_error: expected a {3 * self.sections} x {3 * self.sections} matrix")
            d = [] if m.size == 0 or not m.any() else m.tolist()
        if (mode_frequency is None) != (mode_damping is None):
            raise UsageError("mode_frequency, mode_damping: a bending mode needs both")
        mode = None if mode_frequency is None else (float(mode_frequency), float(mode_damping))
        lag = None if actuator_lag is None else float(actuator_lag)
        text = _call(self._native.compare, design._native, d, mode, lag, trajectory)
        runs = json.loads(text)
        for r in runs:
            if "trajectory" in r:
                r["trajectory"] = np.array(r["trajectory"], dtype=np.float64, ndmin=2)
        return runs


class ArmDesign:
    """An arm's design: its gains file, the law ``u = sum_j w_j (F_j e + G_j eta_r (+ K_j
    z))`` in tendon space (``ArmSpec.solve()`` or ``ArmDesign.load(path, spec)``)."""

    def __init__(self, native: Any, spec: ArmSpec) -> None:
        self._native = native
        self.spec = spec

    @staticmethod
    def load(path: PathLike, spec: ArmSpec) -> "ArmDesign":
        """The arm gains file at ``path``, checked against ``spec`` (name, hash, rules,
        shapes); ``SpecError`` locates every mismatch."""
        return ArmDesign(_call(_arcsynth.ArmDesign.load, os.fspath(path), spec._native), spec)

    @property
    def path(self) -> Optional[Path]:
        """The file it was loaded from; ``None`` for a design solved and not written."""
        p = self._native.path
        return Path(p) if p is not None else None

    @property
    def F(self) -> np.ndarray:
        """``F_j`` (rules x tendons x 3 S)."""
        return _array(self._native.gains()[0], dtype=np.float64)

    @property
    def K(self) -> np.ndarray:
        """``K_j`` (rules x tendons x 3 S; empty without integral action)."""
        return _array(self._native.gains()[1], dtype=np.float64)

    @property
    def G(self) -> np.ndarray:
        """``G_j`` (rules x tendons x 3 S)."""
        return _array(self._native.gains()[2], dtype=np.float64)

    @property
    def points(self) -> np.ndarray:
        """The rules' operating points (rules x 3 S)."""
        return _array(self._native.points, dtype=np.float64)

    @property
    def certificate(self) -> Dict[str, Any]:
        """``[certificate]`` of the gains file: status, margin, ``X``, the grid report and,
        where there is one, the proof."""
        return json.loads(_call(self._native.certificate_json))

    def rendered_check(self) -> Dict[str, Any]:
        """The independent check, again, of the law the spec's module computes from these
        gains (rounded to its precision, inconsistent part removed), with the file's ``X``
        and the spec's levels: ``certified``, ``margin``, ``worst``, ..."""
        return json.loads(_call(self._native.rendered_check_json))

    def to_toml(self) -> str:
        """The gains file's text, as ``synth solve`` writes it."""
        return _call(self._native.to_toml)
