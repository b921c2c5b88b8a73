"""Parameter spaces: named axes whose Cartesian product is the set of jobs.

Every job has a position (one index per axis), a stable key made from its
coordinate labels and a seed derived from the root seed and its position, so
that a job computes the same bits whatever the order, worker or run it lands in.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._hashing import canonical_json, digest, digest_int, identity

__all__ = ["Axis", "Job", "MAX_REDRAWS", "ParameterSpace", "RandomAxis", "RESERVED_NAMES"]

#: Names the engine uses for its own variables in the store.
RESERVED_NAMES = frozenset({"done", "failed", "error"})

_JOB_STREAM = 0  # first spawn-key word of job seeds
_DRAW_STREAM = 1  # first spawn-key word of the random axes' draws
#: Most new draws of one repeated draw of a ``distinct`` random axis before the repeat stays.
MAX_REDRAWS = 1000


def _check_name(name: object) -> str:
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"axis name must be a Python identifier, got {name!r}")
    if name in RESERVED_NAMES:
        raise ValueError(f"axis name {name!r} is reserved (reserved: {sorted(RESERVED_NAMES)})")
    return name


def _scalar_label(name: str, value: Any) -> bool | int | float | str:
    value = value.item() if isinstance(value, np.generic) else value
    if isinstance(value, bool | int | float | str):
        return value
    raise ValueError(
        f"axis {name!r}: value {value!r} is not a scalar (int, float, str, bool); "
        "pass `labels=` to name non-scalar values"
    )


def _coordinate(labels: Sequence[bool | int | float | str]) -> np.ndarray:
    if all(isinstance(v, str) for v in labels):
        return np.array(labels, dtype=str)  # fixed width: reads back as plain str
    if any(isinstance(v, str) for v in labels):
        raise ValueError(f"axis labels mix strings and numbers: {list(labels)!r}")
    return np.asarray(labels)


@dataclass(frozen=True, eq=False)
class Axis:
    """A sweep dimension with explicit values.

    Parameters
    ----------
    name : str
        Dimension name in the store (a Python identifier).
    values : sequence
        The parameter values handed to the job, in coordinate order.
    units : str, optional
        ``units`` attribute of the coordinate (e.g. ``"s"``).
    long_name : str, optional
        ``long_name`` attribute of the coordinate.
    labels : sequence of scalars, optional
        Coordinate values, one per value; required when ``values`` are not
        scalars (e.g. dicts of options), defaults to ``values`` otherwise.
        Labels must be unique; they make the job keys.
    coords : mapping of str to sequence of scalars, optional
        Non-dimension coordinates along the axis, one value per label (e.g. the
        kind of each labelled entry); descriptive, not part of the fingerprint.

    Examples
    --------
    >>> Axis("tau0", [0.05, 5.0], units="s").labels
    (0.05, 5.0)
    >>> Axis("profile", [{"m": 1.0}, {"m": 2.0}], labels=["light", "heavy"]).labels
    ('light', 'heavy')
    >>> Axis("profile", ["a(x=1)", "a(x=2)", "b"], coords={"kind": ["a", "a", "b"]}).coords
    {'kind': ('a', 'a', 'b')}
    """

    name: str
    values: Sequence[Any]  # a tuple once constructed
    units: str | None = None
    long_name: str | None = None
    # given or not, a tuple once constructed (the values when not given)
    labels: tuple[bool | int | float | str, ...] = None  # type: ignore[assignment]
    # given or not, a mapping of tuples once constructed
    coords: Mapping[str, Sequence[bool | int | float | str]] = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        _check_name(self.name)
        values = tuple(self.values)
        if not values:
            raise ValueError(f"axis {self.name!r} has no values")
        raw = values if self.labels is None else tuple(self.labels)
        if len(raw) != len(values):
            raise ValueError(f"axis {self.name!r}: {len(raw)} labels for {len(values)} values")
        labels = tuple(_scalar_label(self.name, v) for v in raw)
        if len(set(labels)) != len(labels):
            raise ValueError(f"axis {self.name!r}: labels are not unique: {list(labels)!r}")
        _coordinate(labels)
        coords = {}
        for key, column in (self.coords or {}).items():
            _check_name(key)
            column = tuple(_scalar_label(key, v) for v in column)
            if len(column) != len(values):
                raise ValueError(
                    f"axis {self.name!r}: coordinate {key!r} has {len(column)} "
                    f"values for {len(values)} labels"
                )
            _coordinate(column)
            coords[key] = column
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "coords", coords)

    def __len__(self) -> int:
        return len(self.values)

    def coordinate(self) -> np.ndarray:
        """Coordinate values of the dimension (the labels)."""
        return _coordinate(self.labels)

    def coordinate_attrs(self) -> dict[str, str]:
        """``units`` and ``long_name`` attributes of the coordinate."""
        attrs = {"long_name": self.long_name or self.name}
        if self.units is not None:
            attrs["units"] = self.units
        return attrs

    def extra_coordinates(self) -> dict[str, np.ndarray]:
        """The non-dimension coordinates along the axis (``coords``), as arrays."""
        return {key: _coordinate(column) for key, column in self.coords.items()}

    def describe(self) -> dict[str, Any]:
        """JSON description (part of the sweep's fingerprint)."""
        return {
            "kind": "explicit",
            "name": self.name,
            "labels": list(self.labels),
            "units": self.units,
            "long_name": self.long_name,
        }


@dataclass(frozen=True, eq=False)
class RandomAxis:
    """A sweep dimension whose k-th value is the k-th seeded random draw.

    Parameters
    ----------
    name : str
        Dimension name; its coordinate is the draw index ``0 .. n_draws - 1``.
    n_draws : int
        Number of draws (length of the dimension).
    draw : callable
        ``draw(rng, k, params) -> value``: the k-th value, made from ``rng``
        (a :class:`numpy.random.Generator`) and ``params``, the values of the
        ``depends_on`` axes for this job. Must be a pure function of its
        arguments. The value is handed to the job as ``params[name]``.
    depends_on : sequence of str, optional
        Explicit axes the draw depends on (e.g. a number of items to pick).
    nested : bool, optional
        If true, draw ``k`` gets the same random stream for every value of the
        ``depends_on`` axes (common random numbers). A draw taking a prefix of
        one random sequence, e.g. ``rng.permutation(n)[:m]``, then gives nested
        draws: the draw for a smaller ``m`` is contained in the one for a larger
        ``m``. If false (default) every value of the ``depends_on`` axes gets
        its own independent stream.
    units, long_name : str, optional
        Attributes of the coordinate.
    distinct : callable, optional
        ``distinct(params) -> int``: how many different values ``V`` the draw can give
        for these values of the ``depends_on`` axes. Draw ``k < V`` equal to an earlier
        one is drawn again, from a stream of its own, until it differs (at most
        :data:`MAX_REDRAWS` times): the first ``min(V, n_draws)`` draws are distinct,
        later ones may repeat, and :meth:`ParameterSpace.repeated_draws` counts the
        repeats. With ``nested``, a draw is drawn again for every ``depends_on`` value at
        once (the draws stay nested) when it repeats at any value where a new one exists.

    Notes
    -----
    The stream of draw ``k`` is ``SeedSequence(root_seed, spawn_key=(1, h(name), k,
    h(labels of depends_on)))`` (the last word omitted when ``nested``), with ``h``
    a 64-bit digest: it depends on the axis name and the *labels* of the axes it
    depends on, not on their positions, so extending an axis keeps earlier draws.
    The ``r``-th new draw of a repeat appends ``r`` to that spawn key, so a draw that
    repeats nothing is the same with and without ``distinct``.
    """

    name: str
    n_draws: int
    draw: Callable[[np.random.Generator, int, dict[str, Any]], Any]
    depends_on: tuple[str, ...] = ()
    nested: bool = False
    units: str | None = None
    long_name: str | None = None
    distinct: Callable[[dict[str, Any]], int] | None = None

    def __post_init__(self) -> None:
        _check_name(self.name)
        if not isinstance(self.n_draws, int | np.integer) or self.n_draws < 1:
            raise ValueError(
                f"random axis {self.name!r}: n_draws must be a positive int, got {self.n_draws!r}"
            )
        if not callable(self.draw):
            raise TypeError(f"random axis {self.name!r}: draw must be callable")
        depends_on = (self.depends_on,) if isinstance(self.depends_on, str) else self.depends_on
        object.__setattr__(self, "n_draws", int(self.n_draws))
        object.__setattr__(self, "depends_on", tuple(depends_on))

    def __len__(self) -> int:
        return self.n_draws

    @property
    def labels(self) -> tuple[int, ...]:
        """Coordinate values: the draw indices."""
        return tuple(range(self.n_draws))

    def coordinate(self) -> np.ndarray:
        """Coordinate values of the dimension (draw indices, int64)."""
        return np.arange(self.n_draws, dtype=np.int64)

    def coordinate_attrs(self) -> dict[str, str]:
        """``long_name`` (and ``units``) plus a note of how the draws are made."""
        attrs = {
            "long_name": self.long_name or f"random draw index of {self.name}",
            "random_draw": "seeded draw k from the sweep's root seed",
            "depends_on": " ".join(self.depends_on),
            "nested": str(self.nested).lower(),
        }
        if self.units is not None:
            attrs["units"] = self.units
        return attrs

    def describe(self) -> dict[str, Any]:
        """JSON description (part of the sweep's fingerprint)."""
        return {
            "kind": "random",
            "name": self.name,
            "n_draws": self.n_draws,
            "depends_on": list(self.depends_on),
            "nested": self.nested,
            "units": self.units,
            "long_name": self.long_name,
        }


@dataclass(frozen=True)
class Job:
    """One point of a parameter space.

    Attributes
    ----------
    index : tuple of int
        Position along each axis, in the space's dimension order.
    params : dict
        Parameter values handed to the job function, by axis name.
    labels : dict
        Coordinate labels, by axis name.
    key : str
        Stable 16-character key: digest of the canonical JSON of ``labels``.
    seed : numpy.random.SeedSequence
        ``SeedSequence(root_seed, spawn_key=(0, *index))``.
    """

    index: tuple[int, ...]
    params: dict[str, Any] = field(repr=False)
    labels: dict[str, Any]
    key: str
    seed: np.random.SeedSequence = field(repr=False)


AxisLike = Axis | RandomAxis


class ParameterSpace:
    """The Cartesian product of named axes, with a root seed.

    Parameters
    ----------
    axes : sequence of Axis or RandomAxis
        The dimensions, outermost first (C order: the last axis varies fastest).
    seed : int
        Root seed (non-negative) of every job's and every draw's random stream.

    Examples
    --------
    >>> space = ParameterSpace([Axis("a", [1, 2]), Axis("b", ["x", "y", "z"])], seed=7)
    >>> space.shape, space.size
    ((2, 3), 6)
    >>> job = space.job((1, 2))
    >>> job.params
    {'a': 2, 'b': 'z'}
    >>> job.seed.spawn_key
    (0, 1, 2)
    """

    def __init__(self, axes: Sequence[AxisLike], seed: int) -> None:
        axes = tuple(axes)
        if not axes:
            raise ValueError("a parameter space needs at least one axis")
        for axis in axes:
            if not isinstance(axis, Axis | RandomAxis):
                raise TypeError(f"axes must be Axis or RandomAxis, got {type(axis).__name__}")
        names = [a.name for a in axes]
        if len(set(names)) != len(names):
            raise ValueError(f"axis names are not unique: {names}")
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        self._axes = axes
        self._pos = {n: i for i, n in enumerate(names)}
        self.seed = int(seed)
        for axis in axes:
            for dep in getattr(axis, "depends_on", ()):
                if dep not in self._pos or not isinstance(self[dep], Axis):
                    raise ValueError(
                        f"random axis {axis.name!r} depends on {dep!r}, "
                        f"which is not an explicit axis of the space {names}"
                    )
        self._draws: dict[tuple[str, int, tuple[int, ...]], Any] = {}
        self._digests: dict[tuple, int] = {}  # digest_int of names and labels, by value
        self._fingerprint: str | None = None

    # -- shape -----------------------------------------------------------------------------
    @property
    def axes(self) -> tuple[AxisLike, ...]:
        """The axes, in dimension order."""
        return self._axes

    @property
    def dims(self) -> tuple[str, ...]:
        """Dimension names, in order."""
        return tuple(a.name for a in self._axes)

    @property
    def shape(self) -> tuple[int, ...]:
        """Length of each dimension."""
        return tuple(len(a) for a in self._axes)

    @property
    def size(self) -> int:
        """Number of jobs."""
        return math.prod(self.shape)

    def __len__(self) -> int:
        return self.size

    @property
    def draw_count(self) -> int:
        """Number of random draws the space makes (and its :meth:`fingerprint` hashes):
        per random axis, its ``n_draws`` times the lengths of its ``depends_on`` axes.

        Examples
        --------
        >>> space = ParameterSpace(
        ...     [Axis("m", [1, 2, 3]), RandomAxis("p", 10, lambda rng, k, p: k, depends_on="m")],
        ...     seed=0,
        ... )
        >>> space.size, space.draw_count
        (30, 30)
        """
        return sum(
            a.n_draws * math.prod(len(self[d]) for d in a.depends_on)
            for a in self._axes
            if isinstance(a, RandomAxis)
        )

    def __getitem__(self, name: str) -> AxisLike:
        return self._axes[self._pos[name]]

    def __repr__(self) -> str:
        dims = ", ".join(f"{n}: {s}" for n, s in zip(self.dims, self.shape, strict=True))
        return f"ParameterSpace({dims}; seed={self.seed})"

    def ravel(self, index: Sequence[int]) -> int:
        """Flat (C-order) position of a job index."""
        return int(np.ravel_multi_index(tuple(index), self.shape))

    def unravel(self, flat: int) -> tuple[int, ...]:
        """Job index of a flat (C-order) position."""
        return tuple(int(i) for i in np.unravel_index(int(flat), self.shape))

    # -- jobs ------------------------------------------------------------------------------
    def job(self, index: int | Sequence[int]) -> Job:
        """The job at ``index`` (a tuple of positions, or a flat C-order position)."""
        if isinstance(index, int | np.integer):
            index = self.unravel(int(index))
        index = tuple(int(i) for i in index)
        if len(index) != len(self._axes) or not all(
            0 <= i < n for i, n in zip(index, self.shape, strict=True)
        ):
            raise IndexError(f"job index {index} out of range for shape {self.shape}")
        params: dict[str, Any] = {}
        labels: dict[str, Any] = {}
        for axis, i in zip(self._axes, index, strict=True):
            if isinstance(axis, Axis):
                labels[axis.name], params[axis.name] = axis.labels[i], axis.values[i]
            else:  # a draw's label is its index (not the whole tuple of them, per job)
                labels[axis.name], params[axis.name] = i, self._draw(axis, i, index)
        seed = np.random.SeedSequence(self.seed, spawn_key=(_JOB_STREAM, *index))
        return Job(index=index, params=params, labels=labels, key=digest(labels), seed=seed)

    def jobs(self) -> Iterator[Job]:
        """All jobs in C order."""
        for index in itertools.product(*(range(n) for n in self.shape)):
            yield self.job(index)

    __iter__ = jobs

    # -- random axes -----------------------------------------------------------------------
    def draw_seed(
        self, axis: RandomAxis, k: int, dep_labels: Mapping[str, Any]
    ) -> np.random.SeedSequence:
        """Seed of draw ``k`` of ``axis`` for the given labels of its ``depends_on`` axes."""
        key: tuple[int, ...] = (_DRAW_STREAM, self._digest(axis.name), k)
        if axis.depends_on and not axis.nested:
            key += (self._digest(dict(dep_labels)),)
        return np.random.SeedSequence(self.seed, spawn_key=key)

    def _digest(self, value: str | dict[str, Any]) -> int:
        """:func:`digest_int` of an axis name or of labels, computed once per value (its
        type in the key: ``1``, ``1.0`` and ``True`` are equal keys but other JSON)."""
        items = value.items() if isinstance(value, dict) else (("", value),)
        key = (isinstance(value, dict), *((k, type(v), v) for k, v in items))
        if key not in self._digests:
            self._digests[key] = digest_int(value)
        return self._digests[key]

    def _explicit(self, name: str) -> Axis:
        """The explicit axis ``name`` (a random axis depends only on those: checked at init)."""
        axis = self[name]
        assert isinstance(axis, Axis)
        return axis

    def _draw(self, axis: RandomAxis, k: int, index: tuple[int, ...]) -> Any:
        dep_pos = tuple(index[self._pos[d]] for d in axis.depends_on)
        cache_key = (axis.name, k, dep_pos)
        if cache_key not in self._draws:
            if axis.distinct is not None:
                self._draw_distinct(axis, dep_pos)
            else:
                labels, values = self._dep(axis, dep_pos)
                rng = np.random.default_rng(self.draw_seed(axis, k, labels))
                self._draws[cache_key] = axis.draw(rng, k, values)
        return self._draws[cache_key]

    def _dep(self, axis: RandomAxis, dep_pos: tuple[int, ...]) -> tuple[dict, dict]:
        """Labels and values of ``axis``'s ``depends_on`` axes at positions ``dep_pos``."""
        deps = [self._explicit(d) for d in axis.depends_on]
        labels = {a.name: a.labels[i] for a, i in zip(deps, dep_pos, strict=True)}
        values = {a.name: a.values[i] for a, i in zip(deps, dep_pos, strict=True)}
        return labels, values

    def _draw_distinct(self, axis: RandomAxis, dep_pos: tuple[int, ...]) -> None:
        """Every draw of a ``distinct`` axis at ``dep_pos`` (all dep positions if nested)."""
        every = itertools.product(*(range(len(self[d])) for d in axis.depends_on))
        group = list(every) if axis.nested else [dep_pos]
        deps = {pos: self._dep(axis, pos) for pos in group}
        count = axis.distinct
        assert count is not None  # called for distinct axes only
        n_values = {pos: count(values) for pos, (_, values) in deps.items()}
        seen: dict[tuple, set[str]] = {pos: set() for pos in group}
        for k in range(axis.n_draws):
            for redraw in range(MAX_REDRAWS + 1):
                drawn = {}
                for pos, (labels, values) in deps.items():
                    seed = self.draw_seed(axis, k, labels)
                    if redraw:
                        seed = np.random.SeedSequence(
                            self.seed, spawn_key=(*seed.spawn_key, redraw)
                        )
                    drawn[pos] = axis.draw(np.random.default_rng(seed), k, values)
                strict = [p for p, v in drawn.items() if k < n_values[p]]  # a new value exists
                if not any(canonical_json(drawn[p]) in seen[p] for p in strict):
                    break
            for pos, value in drawn.items():
                seen[pos].add(canonical_json(value))
                self._draws[(axis.name, k, pos)] = value

    def repeated_draws(self) -> dict[str, dict[tuple, int]]:
        """Repeats of the ``distinct`` random axes: ``{axis: {labels of depends_on: count}}``.

        A count is the number of draws equal to an earlier draw at those labels (where the
        draw gives fewer than ``n_draws`` different values, or :data:`MAX_REDRAWS` new
        draws all repeated); labels without repeats are left out.
        """
        out: dict[str, dict[tuple, int]] = {}
        for axis in self._axes:
            if not isinstance(axis, RandomAxis) or axis.distinct is None:
                continue
            for dep_pos in itertools.product(*(range(len(self[d])) for d in axis.depends_on)):
                index = [0] * len(self._axes)
                for d, i in zip(axis.depends_on, dep_pos, strict=True):
                    index[self._pos[d]] = i
                values = [canonical_json(self._draw(axis, k, tuple(index))) for k in axis.labels]
                if len(set(values)) < len(values):
                    labels = tuple(self._dep(axis, dep_pos)[0].values())
                    out.setdefault(axis.name, {})[labels] = len(values) - len(set(values))
        return out

    # -- identity --------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """JSON description of the axes and the root seed."""
        return {"seed": self.seed, "axes": [a.describe() for a in self._axes]}

    def fingerprint(self) -> str:
        """Digest of the axes, the root seed and every random draw's value (made once)."""
        if self._fingerprint is None:
            self._fingerprint = self._make_fingerprint()
        return self._fingerprint

    def _make_fingerprint(self) -> str:
        draws = []
        for axis in self._axes:
            if isinstance(axis, RandomAxis):
                deps = [range(len(self[d])) for d in axis.depends_on]
                for k, dep_pos in itertools.product(range(axis.n_draws), itertools.product(*deps)):
                    index = [0] * len(self._axes)
                    for d, i in zip(axis.depends_on, dep_pos, strict=True):
                        index[self._pos[d]] = i
                    draws.append(identity(self._draw(axis, k, tuple(index))))
        return digest({"space": self.describe(), "draws": draws})
