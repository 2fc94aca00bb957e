"""Type stub of forcelattice (the API is documented in __init__.py and docs/python.md)."""

import os
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ScenarioLike = Union[str, os.PathLike[str], Mapping[str, Any]]
Overrides = Union[None, Mapping[str, Any], Sequence[str]]
FloatArray = npt.NDArray[np.float64]

class ForcelatticeError(Exception): ...
class ScenarioError(ForcelatticeError, ValueError): ...
class FileError(ForcelatticeError, OSError): ...
class RunError(ForcelatticeError, RuntimeError): ...

class Record(dict[str, Any]):
    """A dict whose keys are also attributes."""
    def __getattr__(self, name: str) -> Any: ...
    def __dir__(self) -> Iterable[str]: ...

class Profile(Record):
    """A profile (the base, or a requested layer): arrays over its sites."""
    layer: int
    z: float
    x: FloatArray
    sigma_zz: FloatArray
    sigma_xz: FloatArray
    force_z: FloatArray
    force_x: FloatArray
    cell_width: FloatArray
    # ensembles only
    sigma_zz_mean: FloatArray
    sigma_zz_stderr: FloatArray
    sigma_xz_mean: FloatArray
    sigma_xz_stderr: FloatArray

class Result(Record):
    """result.json as nested Records with NumPy arrays."""
    scenario: dict[str, Any]
    base: Profile
    profiles: list[Profile]
    walls: Record
    field: Record
    force_histogram: Record
    theory: Record
    comparison: Record
    diagnostics: Record
    conservation: Record
    timing: Record
    ensemble: Record
    mean_response: Record
    coulomb: Record
    response: Record
    exact_mean: Record
    samples: int
    seed: int
    def to_json(self) -> str: ...
    def write(
        self, dir: Union[str, os.PathLike[str]], overwrite: bool = ..., plots: bool = ...
    ) -> list[str]: ...
    @property
    def summary(self) -> str: ...
    @property
    def is_ensemble(self) -> bool: ...

class RuleList(list[Record]):
    text: str

def run(
    scenario: ScenarioLike,
    set: Overrides = ...,
    threads: Optional[int] = ...,
    progress: Union[bool, Callable[[int, int], Any]] = ...,
    shard: Optional[Tuple[int, int]] = ...,
    force: bool = ...,
) -> Result: ...
def merge(
    shards: Sequence[Union[Result, str, os.PathLike[str]]], allow_partial: bool = ...
) -> Result: ...
def theory(scenario: ScenarioLike, set: Overrides = ...) -> Record: ...
def validate(scenario: ScenarioLike, set: Overrides = ...) -> Record: ...
def rules() -> RuleList: ...
