"""Type stubs of the Rust extension (``kirchhoff._native``). Use the ``kirchhoff`` package's
classes; these calls return plain dicts of numpy arrays and lists."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
ParamValue = Union[float, int, str]

class KirchhoffError(Exception):
    path: Optional[str]
    component: Optional[str]
    time: Optional[float]
    partial: Optional[Dict[str, Any]]

class NetlistError(KirchhoffError): ...
class ModelError(KirchhoffError): ...
class SettingError(KirchhoffError): ...
class NumericalError(KirchhoffError): ...

class Model:
    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Model: ...
    @staticmethod
    def from_json(text: str, path: Optional[Union[str, PathLike[str]]] = None) -> Model: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def path(self) -> str: ...
    def check(self) -> str: ...
    def equations(self, raw: bool = False) -> str: ...
    def parameters(self) -> Dict[str, float]: ...
    def variables(self) -> Dict[str, str]: ...
    def relations(self) -> List[str]: ...
    def simulate(
        self,
        t_end: Optional[float] = None,
        set: Optional[Mapping[str, ParamValue]] = None,
        solver: Optional[str] = None,
        outputs: Optional[Sequence[str]] = None,
        output_interval: Optional[float] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
        initial: Optional[str] = None,
    ) -> Dict[str, Any]: ...
    def equilibrium(
        self,
        t: Optional[float] = None,
        from_time: Optional[float] = None,
        set: Optional[Mapping[str, ParamValue]] = None,
    ) -> Dict[str, Any]: ...
    def modes(
        self,
        at_time: Optional[float] = None,
        from_time: Optional[float] = None,
        set: Optional[Mapping[str, ParamValue]] = None,
        max_freq: Optional[float] = None,
    ) -> Dict[str, Any]: ...
    def linearize(
        self,
        inputs: Sequence[str] = ...,
        outputs: Sequence[str] = ...,
        set: Optional[Mapping[str, ParamValue]] = None,
    ) -> Dict[str, Any]: ...
    def freqresp(
        self,
        input: str,
        output: str,
        freqs: Sequence[float],
        set: Optional[Mapping[str, ParamValue]] = None,
    ) -> Dict[str, FloatArray]: ...
    def sweep(
        self,
        names: Sequence[str],
        first: Sequence[float],
        second: Optional[Sequence[float]] = None,
        set: Optional[Mapping[str, ParamValue]] = None,
        from_time: Optional[float] = None,
        max_freq: Optional[float] = None,
    ) -> Dict[str, Any]: ...
    def points(
        self,
        names: Sequence[str],
        rows: Sequence[Sequence[float]],
        set: Optional[Mapping[str, ParamValue]] = None,
        from_time: Optional[float] = None,
        max_freq: Optional[float] = None,
    ) -> Dict[str, Any]: ...

def library() -> str: ...
