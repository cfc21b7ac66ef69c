"""Kirchhoff from Python: load a netlist, simulate, find equilibria and modes, sweep.

A thin shell over the Rust simulation library (the same code as the ``kirchhoff``
command, so the same numbers)::

    import kirchhoff as kh

    m = kh.Model.load("models/examples/mass_spring.json")
    r = m.simulate(t_end=1.0, set={"spring.k": "2 kN/m"})
    df = r.to_pandas()              # index: time [s]; df.attrs["units"]
    modes = m.modes()               # modes.table (DataFrame), modes.shapes
    sweep = m.sweep({"spring.k": np.linspace(1e3, 4e3, 7)})

Errors are exceptions of this module: :class:`NetlistError` (``path``: the JSON path),
:class:`ModelError` (``path``, ``component``), :class:`SettingError` (``path``: the
keyword) and :class:`NumericalError` (``time``, ``partial``), all :class:`KirchhoffError`.
Every solve releases the GIL; Ctrl-C interrupts it (``KeyboardInterrupt``).
"""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import (
    KirchhoffError,
    ModelError,
    NetlistError,
    NumericalError,
    SettingError,
)

__version__ = _native.__version__

__all__ = [
    "Model",
    "Result",
    "Equilibrium",
    "Modes",
    "Linearization",
    "library",
    "KirchhoffError",
    "NetlistError",
    "ModelError",
    "SettingError",
    "NumericalError",
]

#: A parameter override: a number in SI units, or text with units ("2 kN/m") or an
#: expression of the model's parameters ("=2*k_nom").
ParamValue = Union[float, int, str]


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - the message is the point
        raise ImportError(
            "this needs pandas: pip install 'kirchhoff[pandas]' (or pandas)"
        ) from e
    return pandas


class Result:
    """A transient's time histories.

    ``time`` and each column are float64 numpy arrays (the solver's buffers, not copies);
    ``r["mass.x"]`` is a column, ``units`` maps each name to its SI unit, ``stats`` holds
    the solver counters, ``events`` the events handled (time, roots, time_event).
    """

    def __init__(self, raw: Dict[str, Any], relations: Sequence[str] = ()):
        self.time: np.ndarray = raw["time"]
        self.names: List[str] = list(raw["names"])
        self._columns: List[np.ndarray] = list(raw["columns"])
        self.units: Dict[str, str] = dict(zip(self.names, raw["units"]))
        self.stats: Dict[str, Any] = dict(raw["stats"])
        self.events: List[Dict[str, Any]] = [
            dict(e, relations=[relations[k] for k in e["roots"] if k < len(relations)])
            for e in raw["events"]
        ]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[self.names.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r}; the result has {self.names}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def __len__(self) -> int:
        return len(self.time)

    def __repr__(self) -> str:
        t = f"{self.time[-1]:g} s" if len(self.time) else "no rows"
        return f"<kirchhoff.Result {len(self.time)} rows to {t}, {len(self.names)} columns>"

    @property
    def values(self) -> np.ndarray:
        """All columns as one (rows × columns) array (a copy)."""
        if not self._columns:
            return np.empty((len(self.time), 0))
        return np.column_stack(self._columns)

    def to_pandas(self):
        """A DataFrame indexed by ``time`` (s), one column per variable;
        ``attrs["units"]`` maps each column to its SI unit, ``attrs["stats"]`` the solver
        counters. At an event the time appears twice (left, then right limit)."""
        pd = _pandas()
        df = pd.DataFrame(
            dict(zip(self.names, self._columns)),
            index=pd.Index(self.time, name="time"),
        )
        df.attrs["units"] = dict(self.units, time="s")
        df.attrs["stats"] = dict(self.stats)
        return df


@dataclass
class Equilibrium:
    """A static equilibrium: every variable's value, the states, and the Newton figures."""

    t: float
    values: Dict[str, float]
    states: Dict[str, float]
    iterations: int
    residual_norm: float
    continuation_steps: int
    converged: bool = True

    def __getitem__(self, name: str) -> float:
        return self.values[name]


@dataclass
class Modes:
    """Modes at an operating point.

    ``table``: one row per mode (index, freq_hz, damping_ratio, re, im, stable);
    ``shapes``: mode index → DataFrame (state, mag, phase_deg), normalised to the largest;
    ``participation``: mode index → {component: share}; ``operating_point``: time and kind.
    """

    table: Any
    shapes: Dict[int, Any]
    participation: Dict[int, Dict[str, float]]
    operating_point: Dict[str, Any]
    raw: List[Dict[str, Any]] = field(repr=False, default_factory=list)

    def __len__(self) -> int:
        return len(self.raw)


@dataclass
class Linearization:
    """The linear model at the equilibrium.

    Descriptor form ``E x' = A x + B u``, ``y = C x + D u`` over ``states`` (the first
    ``differential`` of them differential), and the reduced state space ``Ar, Br, Cr, Dr``
    over the differential states. Matrices are numpy arrays, or scipy.sparse CSR
    matrices with ``sparse=True``.
    """

    states: List[str]
    differential: int
    inputs: List[str]
    outputs: List[str]
    E: Any
    A: Any
    B: Any
    C: Any
    D: Any
    Ar: Any
    Br: Any
    Cr: Any
    Dr: Any
    operating_point: Dict[str, float]


def _sweep_frame(raw: Dict[str, Any], names: Sequence[str]):
    pd = _pandas()
    cols = {n: raw[n] for n in names}
    cols.update(
        mode=np.asarray(raw["mode"], dtype=np.int64),
        freq_hz=raw["freq_hz"],
        damping_ratio=raw["damping_ratio"],
        re=raw["re"],
        im=raw["im"],
        stable=np.asarray(raw["stable"], dtype=bool),
    )
    df = pd.DataFrame(cols)
    df.attrs["failures"] = list(raw["failures"])
    return df


def _design_rows(design):
    """The parameter columns of a design (every column but ``tier``) and its rows."""
    names = [str(c) for c in design.columns if c != "tier"]
    rows = [[float(v) for v in row] for row in design[names].itertuples(index=False, name=None)]
    return names, rows


def _points_frame(raw: Dict[str, Any], design, names: Sequence[str]):
    """One row per mode and design point: the design's columns, then the mode's."""
    pd = _pandas()
    at = np.asarray(raw["point"], dtype=np.int64)
    base = design.reset_index(drop=True).iloc[at].reset_index(drop=True)
    modes = pd.DataFrame(
        {
            "point": at,
            "mode": np.asarray(raw["mode"], dtype=np.int64),
            "freq_hz": np.asarray(raw["freq_hz"], dtype=float),
            "damping_ratio": np.asarray(raw["damping_ratio"], dtype=float),
            "re": np.asarray(raw["re"], dtype=float),
            "im": np.asarray(raw["im"], dtype=float),
            "stable": np.asarray(raw["stable"], dtype=bool),
        }
    )
    df = pd.concat([modes[["point"]], base, modes.drop(columns=["point"])], axis=1)
    df.attrs["failures"] = [tuple(f) for f in raw["failures"]]
    return df


class Model:
    """A netlist, loaded and flattened.

    Make one with :meth:`load`, :meth:`from_json` or :meth:`from_dict`. A model pickles as
    its netlist text (and is flattened again where it is unpickled), which is how
    :mod:`kirchhoff.dask` sends it to workers.
    """

    def __init__(self, native: "_native.Model"):
        self._m = native

    # -- construction -------------------------------------------------------------------
    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "Model":
        """Load and flatten a netlist file."""
        return cls(_native.Model.load(os.fspath(path)))

    @classmethod
    def from_json(cls, text: str, path: Optional[Union[str, os.PathLike]] = None) -> "Model":
        """Load from JSON text; ``path`` names it in messages and anchors relative
        ``extends`` and super-component files."""
        return cls(_native.Model.from_json(text, None if path is None else os.fspath(path)))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], path: Optional[Union[str, os.PathLike]] = None) -> "Model":
        """Load from a netlist as Python data (what ``json.load`` gives)."""
        return cls.from_json(json.dumps(d), path)

    def __reduce__(self):
        return (Model.from_json, (self._m.source, os.fspath(self._m.path)))

    def __repr__(self) -> str:
        return f"<kirchhoff.Model {self.name!r} from {os.fspath(self.path)!r}>"

    # -- the model ----------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._m.name

    @property
    def path(self) -> str:
        return os.fspath(self._m.path)

    @property
    def source(self) -> str:
        """The netlist text."""
        return self._m.source

    def check(self) -> Dict[str, Any]:
        """What ``kirchhoff check --json`` reports: the counts (states, algebraics,
        equations, components, events, aliases eliminated, raw equations, Jacobian
        nonzeros) and ``user_components``, the instances of the model's own component
        definitions. Like the CLI it checks the whole file: declared outputs and, when the
        model has ``experiment.t_end``, the experiment (a :class:`SettingError` or
        :class:`NetlistError` otherwise)."""
        import json

        return json.loads(self._m.check())

    def equations(self, raw: bool = False) -> str:
        """The text of ``kirchhoff equations`` (``raw``: only the flattened system)."""
        return self._m.equations(raw)

    def parameters(self) -> Dict[str, float]:
        """Every parameter that may be set, with its value (SI)."""
        return self._m.parameters()

    def variables(self) -> Dict[str, str]:
        """Every variable with its SI unit."""
        return self._m.variables()

    def relations(self) -> List[str]:
        """The event conditions, by root index (as ``Result.events`` refers to them)."""
        return self._m.relations()

    # -- analyses -----------------------------------------------------------------------
    def simulate(
        self,
        t_end: Optional[float] = None,
        set: Optional[Mapping[str, ParamValue]] = None,
        solver: Optional[str] = None,
        outputs: Optional[Iterable[str]] = None,
        output_interval: Optional[float] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        initial: Optional[str] = None,
    ) -> Result:
        """Integrate in time, as ``kirchhoff simulate`` does.

        Every ``None`` takes the model's ``experiment`` (then: ``output_interval =
        t_end/500``, ``rtol = atol = 1e-6``, ``solver = "esdirk34"``); ``outputs`` defaults
        to the model's outputs, else every variable that is not a port variable;
        ``initial`` is ``"given"`` or ``"equilibrium"``. ``set`` overrides parameters for
        this run only. Raises :class:`NumericalError` (with ``time`` and ``partial``) when
        the solve fails.
        """
        raw = self._m.simulate(
            t_end=None if t_end is None else float(t_end),
            set=None if set is None else dict(set),
            solver=solver,
            outputs=None if outputs is None else [str(o) for o in outputs],
            output_interval=None if output_interval is None else float(output_interval),
            rtol=None if rtol is None else float(rtol),
            atol=None if atol is None else float(atol),
            initial=initial,
        )
        return Result(raw, self._m.relations())

    def equilibrium(
        self,
        t: Optional[float] = None,
        from_time: Optional[float] = None,
        set: Optional[Mapping[str, ParamValue]] = None,
    ) -> Equilibrium:
        """The static equilibrium (every derivative zero), as ``kirchhoff equilibrium``:
        Newton from the start values, or from the transient's state at ``from_time``;
        sources evaluated at ``t`` (default 0, or ``from_time``)."""
        raw = self._m.equilibrium(t=t, from_time=from_time, set=None if set is None else dict(set))
        return Equilibrium(
            t=raw["t"],
            values=raw["values"],
            states=raw["states"],
            iterations=raw["iterations"],
            residual_norm=raw["residual_norm"],
            continuation_steps=raw["continuation_steps"],
        )

    def modes(
        self,
        at_time: Optional[float] = None,
        from_time: Optional[float] = None,
        set: Optional[Mapping[str, ParamValue]] = None,
        max_freq: Optional[float] = None,
    ) -> Modes:
        """Linearise at the equilibrium (or the transient's state at ``at_time``) and list
        the modes, as ``kirchhoff modes``."""
        raw = self._m.modes(
            at_time=at_time, from_time=from_time, set=None if set is None else dict(set), max_freq=max_freq
        )
        pd = _pandas()
        rows = raw["modes"]
        table = pd.DataFrame(
            {
                "index": np.array([m["index"] for m in rows], dtype=np.int64),
                "freq_hz": np.array([m["freq_hz"] for m in rows], dtype=float),
                "damping_ratio": np.array([m["damping_ratio"] for m in rows], dtype=float),
                "re": np.array([m["re"] for m in rows], dtype=float),
                "im": np.array([m["im"] for m in rows], dtype=float),
                "stable": np.array([m["stable"] for m in rows], dtype=bool),
            }
        ).set_index("index")
        shapes = {
            m["index"]: pd.DataFrame(m["shape"], columns=["state", "mag", "phase_deg"]).set_index("state")
            for m in rows
        }
        participation = {m["index"]: dict(m["participation"]) for m in rows}
        return Modes(table, shapes, participation, raw["operating_point"], rows)

    def linearize(
        self,
        inputs: Sequence[str] = (),
        outputs: Sequence[str] = (),
        set: Optional[Mapping[str, ParamValue]] = None,
        sparse: bool = False,
    ) -> Linearization:
        """The descriptor form and the reduced state space at the equilibrium, as
        ``kirchhoff linearize``: ``inputs`` are parameters, ``outputs`` variables."""
        raw = self._m.linearize(list(inputs), list(outputs), None if set is None else dict(set))
        mats = {k: raw[k] for k in ("E", "A", "B", "C", "D", "Ar", "Br", "Cr", "Dr")}
        if sparse:
            try:
                import scipy.sparse as sp
            except ImportError as e:  # pragma: no cover
                raise ImportError("sparse=True needs scipy") from e
            mats = {k: sp.csr_matrix(v) for k, v in mats.items()}
        return Linearization(
            states=raw["states"],
            differential=raw["differential"],
            inputs=raw["inputs"],
            outputs=raw["outputs"],
            operating_point=raw["operating_point"],
            **mats,
        )

    def freqresp(
        self,
        input: str,
        output: str,
        freqs: Iterable[float],
        set: Optional[Mapping[str, ParamValue]] = None,
    ):
        """The frequency response from parameter ``input`` to variable ``output`` at the
        equilibrium, as ``kirchhoff freqresp``: a DataFrame (freq_hz, mag, phase_deg, re, im)."""
        raw = self._m.freqresp(input, output, [float(f) for f in freqs], None if set is None else dict(set))
        pd = _pandas()
        return pd.DataFrame({k: raw[k] for k in ("freq_hz", "mag", "phase_deg", "re", "im")})

    def sweep(
        self,
        params: Mapping[str, Iterable[float]],
        set: Optional[Mapping[str, ParamValue]] = None,
        max_freq: Optional[float] = None,
        from_time: Optional[float] = None,
        client: Any = None,
        batch_size: Optional[int] = None,
    ):
        """Modes at each point of a sweep of one or two parameters, as ``kirchhoff sweep``.

        ``params`` maps one or two parameter names to their values (in order). With two,
        the sweep is a line over the first parameter's values for each value of the
        second. The DataFrame has one row per mode and point (the parameters, mode,
        freq_hz, damping_ratio, re, im, stable), in the CLI's order; ``attrs["failures"]``
        lists the points that failed (also warned). With ``client`` (a
        ``distributed.Client``) the lines run on the cluster (see :mod:`kirchhoff.dask`),
        with the same result.
        """
        names = [str(n) for n in params]
        if len(names) not in (1, 2):
            raise SettingError("params: one or two swept parameters expected")
        values = [[float(v) for v in params[n]] for n in names]
        if client is not None:
            from . import dask as khdask

            return khdask.sweep(
                self, params, client=client, set=set, max_freq=max_freq, from_time=from_time, batch_size=batch_size
            )
        raw = self._m.sweep(
            names,
            values[0],
            values[1] if len(values) == 2 else None,
            None if set is None else dict(set),
            from_time,
            max_freq,
        )
        df = _sweep_frame(raw, names)
        if df.attrs["failures"]:
            warnings.warn(
                f"{len(df.attrs['failures'])} sweep points failed; first: {df.attrs['failures'][0]}",
                RuntimeWarning,
                stacklevel=2,
            )
        return df


    def points(
        self,
        design,
        set: Optional[Mapping[str, ParamValue]] = None,
        max_freq: Optional[float] = None,
        from_time: Optional[float] = None,
        client: Any = None,
        batch_size: Optional[int] = None,
    ):
        """Modes at each point of a design of experiments (see :mod:`kirchhoff.doe`).

        ``design`` is a DataFrame with one column per parameter (a ``tier`` column is carried
        along). Each point's equilibrium is searched on its own, from the start values (or
        from its transient's state at ``from_time``). The DataFrame has one row per mode and
        point: ``point`` (the design row), the design's columns, then mode, freq_hz,
        damping_ratio, re, im, stable; ``attrs["failures"]`` holds (row, message) pairs. With
        ``client`` the rows run on a Dask cluster, with the same result.
        """
        if client is not None:
            from . import dask as khdask

            return khdask.points(self, design, client=client, set=set, max_freq=max_freq, from_time=from_time, batch_size=batch_size)
        names, rows = _design_rows(design)
        raw = self._m.points(names, rows, None if set is None else dict(set), from_time, max_freq)
        df = _points_frame(raw, design, names)
        if df.attrs["failures"]:
            warnings.warn(
                f"{len(df.attrs['failures'])} design points failed; first: {df.attrs['failures'][0]}",
                RuntimeWarning,
                stacklevel=2,
            )
        return df


def library() -> List[Dict[str, Any]]:
    """The component library: one dict per component type (type, summary, source and file
    of its definition, ports, params with SI defaults, units, kinds and domains,
    variables), exactly as ``kirchhoff library --json`` lists it."""
    import json

    return json.loads(_native.library())
