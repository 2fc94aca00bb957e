"""forcelattice: discrete force-transfer lattice models of granular matter, from Python.

Grains in layers pass their forces downward by local rules (two- and three-neighbour rules,
Trollope's rule, the q-model); the result is compared, in the same run, with the rule's
continuum (OSL) limit. This module runs the same pipeline as the ``forcelattice`` command line
(the Rust library's ``app`` layer) and hands the results over as NumPy arrays::

    import forcelattice as fl
    r = fl.run("scenarios/poured_wedge.json", set={"lattice.layers": 800})
    r.base.x, r.base.sigma_zz              # the lattice's base profile
    r.theory.base_profile.sigma_zz         # the continuum solution on the same sites
    r.to_json() == open("out/.../result.json").read()   # the CLI's result.json, byte for byte
    r.write("out/deep")                    # the CLI's files (result.json, CSV, SVG)

Ensembles spread over processes or machines: ``run(..., shard=(k, n))`` for k in 0..n, then
``merge([...])`` gives the same bits as one run (docs/python.md shows concurrent.futures and
Dask). Errors: :class:`ScenarioError` (a ``ValueError``), :class:`FileError` (an ``OSError``),
:class:`RunError` (a ``RuntimeError``); Ctrl-C stops a run with ``KeyboardInterrupt``.
"""

from __future__ import annotations

import json
import os
import sys
import time
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Tuple, Union

from . import _forcelattice as _native
from ._errors import FileError, ForcelatticeError, RunError, ScenarioError

__version__ = _native.__version__

__all__ = [
    "run",
    "merge",
    "theory",
    "validate",
    "rules",
    "Result",
    "Record",
    "RuleList",
    "ForcelatticeError",
    "ScenarioError",
    "FileError",
    "RunError",
]

ScenarioLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
Overrides = Union[None, Mapping[str, Any], Sequence[str]]


class Record(dict):
    """A dict whose keys are also attributes: ``r["base"]["sigma_zz"]`` is ``r.base.sigma_zz``."""

    __slots__ = ()

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(
                f"no key {name!r} here (keys: {', '.join(map(str, self.keys()))})"
            ) from None

    def __dir__(self) -> Iterable[str]:
        return list(super().__dir__()) + [k for k in self.keys() if isinstance(k, str)]


def _records(v: Any) -> Any:
    """Dicts (recursively, through lists) as Records; arrays and scalars as they are."""
    if isinstance(v, dict):
        return Record((k, _records(x)) for k, x in v.items())
    if isinstance(v, list):
        return [_records(x) for x in v]
    return v


class Result(Record):
    """A run's result: result.json as nested Records with NumPy arrays.

    Keys are result.json's (``base``, ``profiles``, ``walls``, ``field``, ``force_histogram``,
    ``theory``, ``comparison``, ``diagnostics``, ``timing``, ``ensemble``, ...); each profile has
    the arrays ``x``, ``sigma_zz``, ``sigma_xz``, ``force_z``, ``force_x``, ``cell_width`` and, for
    an ensemble, ``sigma_zz_mean``, ``sigma_zz_stderr``, ``sigma_xz_mean``, ``sigma_xz_stderr``.
    A point-load response also carries ``response`` (its heat map: ``x``, ``z`` and ``sigma_zz``
    of shape (len(z), len(x)), the data of response.svg), which result.json does not hold; a
    noisy one also ``exact_mean`` (the exact ensemble-mean recursion's ``base`` and ``profiles``:
    the dashed curves of profiles.svg).
    """

    __slots__ = ("_native",)

    def __init__(self, native: Any, tree: dict) -> None:
        super().__init__(_records(tree))
        self._native = native

    def to_json(self) -> str:
        """result.json as the command line writes it (the same library function), as text."""
        return self._native.to_json()

    def write(self, dir: Union[str, "os.PathLike[str]"], overwrite: bool = False, plots: bool = True) -> list:
        """Write the run into ``dir`` as ``forcelattice run --out DIR`` does: result.json, the CSV
        tables, partial.json for an ensemble (so the CLI's ``merge`` reads it) and, with
        ``plots``, the SVG pictures. Returns the paths written. An existing result.json is kept
        (FileError) unless ``overwrite``."""
        return [str(p) for p in self._native.write(os.fspath(dir), overwrite, plots)]

    @property
    def summary(self) -> str:
        """The command line's summary of the run (load conserved, base peak, continuum L1, ...)."""
        return self._native.summary()

    @property
    def is_ensemble(self) -> bool:
        """True for a noisy rule's ensemble (or a shard of one): it can be merged."""
        return self._native.is_ensemble()

    def __repr__(self) -> str:
        name = self.get("scenario", {}).get("name", "")
        return f"<forcelattice.Result {name!r}: {', '.join(self.keys())}>"

    def __reduce__(self):
        # a Result holds native state (the ensemble's exact sums, the outcome)
        raise TypeError(
            "a forcelattice.Result cannot be pickled: in a process pool or on a cluster, write it "
            "(r.write(dir)) and merge the directories (forcelattice.merge([dir, ...])), or return "
            "r.to_json() or the arrays you need; threads need no pickling (the GIL is released)"
        )


class RuleList(list):
    """The rules (one Record each: kind, summary, params, continuum, notes, example); ``str()`` of
    it is ``forcelattice rules``' text."""

    def __init__(self, text: str, items: list) -> None:
        super().__init__(_records(items))
        self.text = text

    def __str__(self) -> str:
        return self.text


def _scenario(scenario: ScenarioLike) -> Tuple[Optional[str], Optional[str]]:
    """(path, None) for a path, (None, JSON text) for a dict."""
    if isinstance(scenario, Mapping):
        try:
            return None, json.dumps(scenario, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise ScenarioError(f"the scenario dict is not JSON: {e}") from None
    if isinstance(scenario, (str, os.PathLike)):
        return os.fspath(scenario), None
    raise TypeError(f"scenario: a path or a dict, not {type(scenario).__name__}")


def _overrides(set: Overrides) -> list:
    """``--set PATH=VALUE`` strings: a dict's values as JSON, or the strings as given."""
    if set is None:
        return []
    if isinstance(set, Mapping):
        out = []
        for k, v in set.items():
            try:
                out.append(f"{k}={json.dumps(v, allow_nan=False)}")
            except (TypeError, ValueError) as e:
                raise ScenarioError(f"bad override `{k}`: the value is not JSON: {e}") from None
        return out
    if isinstance(set, str):
        return [set]
    return [str(s) for s in set]


class _Bar:
    """``progress=True``: one line on sys.stderr, rewritten (``\\r``) at most twice a second."""

    def __init__(self) -> None:
        self.t0 = time.monotonic()
        self.last = 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if done < total and now - self.last < 0.5:
            return
        self.last = now
        elapsed = now - self.t0
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = f"{(total - done) / rate:.0f}s" if rate > 0 else "?"
        pct = 100.0 * done / total if total else 100.0
        end = "\n" if done >= total else ""
        sys.stderr.write(
            f"\r{pct:5.1f}% {done}/{total} realisations, {elapsed:.0f}s elapsed, ETA {eta}, "
            f"{rate:.3g}/s{end}"
        )
        sys.stderr.flush()


def run(
    scenario: ScenarioLike,
    set: Overrides = None,
    threads: Optional[int] = None,
    progress: Union[bool, Callable[[int, int], Any]] = False,
    shard: Optional[Tuple[int, int]] = None,
    force: bool = False,
) -> Result:
    """Run a scenario, like ``forcelattice run`` (nothing is written: see :meth:`Result.write`).

    scenario: a scenario file's path, or a dict in the scenario format (docs/scenario-format.md).
    set: dotted-path overrides, like the CLI's ``--set``: ``{"lattice.layers": 800, "rule.k": 0.3}``
        (values are JSON: numbers, strings, lists, dicts), or a list of ``"PATH=VALUE"`` strings.
    threads: worker threads, like ``--threads`` (None or 0: all cores); the result does not
        depend on it, bit for bit.
    progress: True for a progress line on stderr, or a callable ``f(done, total)`` called with the
        realisations done (ensembles only, from the calling thread).
    shard: ``(k, n)``: only realisations of shard k of n of a noisy rule's ensemble, a partial
        result for :func:`merge`, like ``--shard k/n``.
    force: run even when the cost estimate is above the limits, like ``--force``.

    The GIL is released while the lattice runs; Ctrl-C raises KeyboardInterrupt and stops the run
    (within one batch of realisations or 32 layers).
    """
    path, text = _scenario(scenario)
    if threads is not None and (not isinstance(threads, int) or threads < 0):
        raise ValueError(f"threads: a number >= 0 (0 or None: all cores), not {threads!r}")
    if shard is not None:
        k, n = shard
        if not (isinstance(k, int) and isinstance(n, int) and 0 <= k < n):
            raise ScenarioError(
                f"shard {shard!r}: need (k, n) with 0 <= k < n (shards are numbered 0 .. n-1)"
            )
        shard = (k, n)
    cb = _Bar() if progress is True else (progress or None)
    if cb is not None and not callable(cb):
        raise TypeError("progress: True, False or a callable f(done, total)")
    native, tree = _native.run(
        path, text, _overrides(set), threads or 0, shard, bool(force), cb
    )
    return Result(native, tree)


def merge(shards: Sequence[Union[Result, str, "os.PathLike[str]"]], allow_partial: bool = False) -> Result:
    """Combine shards into one result, like ``forcelattice merge``: bit-identical to one run.

    shards: results of ``run(..., shard=(k, n))`` and/or shard output directories (each holding
        the partial.json that ``Result.write`` or ``forcelattice run --shard`` wrote).
    allow_partial: merge shards that miss some realisations (the result is marked partial, like
        ``merge --partial``); otherwise that is a ScenarioError naming the missing ranges.
    """
    items = []
    for s in shards:
        if isinstance(s, Result):
            items.append(s._native)
        elif isinstance(s, (str, os.PathLike)):
            items.append(os.fspath(s))
        else:
            raise TypeError(f"merge takes Results and shard directories, not {type(s).__name__}")
    native, tree = _native.merge(items, bool(allow_partial))
    return Result(native, tree)


def theory(scenario: ScenarioLike, set: Overrides = None) -> Record:
    """What the continuum predicts for a scenario, without running the lattice (``forcelattice
    theory --json``): nested Records of NumPy arrays (``base_profile``, ``osl``, ``point_response``,
    ``notes``, ...)."""
    path, text = _scenario(scenario)
    return _records(_native.theory(path, text, _overrides(set)))


def validate(scenario: ScenarioLike, set: Overrides = None) -> Record:
    """Check a scenario as ``run`` would, without running it (``forcelattice validate``).

    Returns a Record: ``message`` (the CLI's text), ``estimate`` (grains, grain_updates, seconds,
    memory_bytes, output_bytes), ``refusal`` (why run refuses it without ``force``, or None) and
    ``scenario`` (normalised, defaults filled in). An invalid scenario raises ScenarioError.
    """
    path, text = _scenario(scenario)
    return _records(_native.validate(path, text, _overrides(set)))


def rules() -> RuleList:
    """The rules, their parameters, valid ranges and continuum limits (``forcelattice rules``)."""
    text, items = _native.rules()
    return RuleList(text, items)
