"""The records of a vectorised run as columns (docs/architecture.md "Record fields").

:class:`RecordColumns` is a sequence of :class:`~mavsim.records.ReplicationRecord` that
holds one array per field and builds a record only when one is read: the fast engines fill
it from their kernels' arrays, and the tables, summaries, sweep shards and run folders read
the arrays (:func:`mavsim.records.records_table`, :mod:`mavsim.analysis`), so a fast run of
many replications never builds the objects. :func:`sorted_by_replication` and
:func:`replication_indices` work on lists of records and on columns alike.
"""

from __future__ import annotations

import operator
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any, overload

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from mavsim.errors import EngineError
from mavsim.records import REPLICATION_FIELDS, REPLICATION_SCHEMA, ReplicationRecord

__all__ = ["RecordColumns", "replication_indices", "sorted_by_replication"]

#: The Python type of each replication field (the schema's), for building records.
_FIELD_TYPES: dict[str, type] = {
    f.name: {"int64": int, "double": float, "bool": bool, "string": str}[str(f.type)]
    for f in REPLICATION_SCHEMA
}
_DTYPES: dict[type, Any] = {int: np.int64, float: np.float64, bool: np.bool_, str: object}
#: Rows per block when records are built from the columns (bounds the temporary lists).
_ITER_BLOCK = 8192


def _column_error(name: str, what: str) -> EngineError:
    return EngineError(f"record column {name}: {what}")


def _as_scalar(name: str, value: Any) -> Any:
    """A constant column's value as the field's Python type (never a numpy scalar)."""
    kind = _FIELD_TYPES[name]
    if isinstance(value, np.generic):
        value = value.item()
    if kind is str:
        if not isinstance(value, str):
            raise _column_error(name, f"expected a string, got {value!r}")
        return value
    try:
        out = kind(value)
    except (TypeError, ValueError):
        raise _column_error(name, f"expected {kind.__name__}, got {value!r}") from None
    if kind is not float and out != value:  # e.g. 1.5 for an int field
        raise _column_error(name, f"expected {kind.__name__}, got {value!r}")
    return out


def _as_array(name: str, value: Any, n: int) -> NDArray[Any]:
    """A column's values as a 1-D array of the field's dtype (no copy when it has it)."""
    dtype = _DTYPES[_FIELD_TYPES[name]]
    arr = np.asarray(value, dtype=object) if dtype is object else np.asarray(value)
    if arr.ndim != 1 or arr.shape[0] != n:
        raise EngineError(
            f"record columns of unequal lengths: {name} has shape {arr.shape}, want {n} rows"
        )
    if arr.dtype == dtype:
        return arr
    if dtype is object:
        if not all(isinstance(v, str) for v in arr.tolist()):
            raise _column_error(name, "expected strings")
        return arr
    out = arr.astype(dtype)
    if not np.can_cast(arr.dtype, dtype, "safe") and not np.array_equal(out, arr):
        raise _column_error(name, f"values are not {_FIELD_TYPES[name].__name__}")
    return out


def _same_value(a: Any, b: Any) -> bool:
    """Equal, or both NaN (NaN fields of two records compare equal)."""
    return bool(a == b) or (a != a and b != b)


def _packed(arr: NDArray[Any]) -> Any:
    """A column as pickled: a constant as its value, integers in their narrowest dtype.

    A float column is a constant only when its bits are (``0.0 == -0.0``, and NaNs never
    compare equal), so the pickle gives back the very same values.
    """
    if arr.size and arr.dtype != object:
        bits = arr.view(np.uint64) if arr.dtype == np.float64 else arr
        if (bits == bits[0]).all():
            return arr[0].item()
    if arr.dtype == np.int64 and arr.size:
        lo, hi = int(arr.min()), int(arr.max())
        return arr.astype(np.result_type(np.min_scalar_type(lo), np.min_scalar_type(hi)))
    return arr


def _cell(column: Any, i: int) -> Any:
    """Row `i` of a column as a plain Python value (strings are held as objects already)."""
    if not isinstance(column, np.ndarray):
        return column
    return column[i] if column.dtype == object else column[i].item()


class RecordColumns(Sequence[ReplicationRecord]):
    """The replication records of a run held as columns, built into records on access.

    The vectorised engine's result (``RunResult.records``): one numpy array per field
    of :data:`REPLICATION_FIELDS` (int64, float64, bool; object for strings), or one value
    for a column that is the same in every row. It is a sequence of
    :class:`ReplicationRecord`, so any caller may index, slice or iterate it; the
    writers and summaries read the columns directly (:meth:`column`, :func:`records_table`,
    :func:`mavsim.analysis.summarize`) and never build the records.

    Parameters
    ----------
    columns : mapping
        Field name -> numpy array or list of length `n`, or a scalar (the same in every
        row). Every field of :data:`REPLICATION_FIELDS` is needed; values are cast to the
        field's type when that loses nothing (arrays of the field's dtype are kept, not
        copied).
    n : int
        The number of rows.

    Raises
    ------
    EngineError
        A field is missing, a column's length is not `n`, or its values do not fit the
        field's type.

    Notes
    -----
    ``records[i]`` builds the :class:`ReplicationRecord` of row ``i`` with plain Python
    values (as ``ndarray.tolist`` gives them), negative indices counting from the end; a
    slice gives a :class:`RecordColumns`. Two containers, or a container and any
    sequence of records, are equal when they have the same length and equal records in
    the same order, a NaN field being equal to a NaN field. A pickle holds the arrays
    (constants as one value, integers in their narrowest dtype), not record objects.
    """

    __slots__ = ("_cols", "_n")

    def __init__(self, columns: Mapping[str, Any], n: int) -> None:
        missing = [name for name in REPLICATION_FIELDS if name not in columns]
        if missing:
            raise EngineError(f"record columns missing: {', '.join(missing)}")
        self._n = int(n)
        cols: dict[str, Any] = {}
        for name in REPLICATION_FIELDS:
            v = columns[name]
            is_seq = isinstance(v, np.ndarray | list | tuple)
            cols[name] = _as_array(name, v, self._n) if is_seq else _as_scalar(name, v)
        self._cols = cols

    @classmethod
    def from_records(cls, records: Iterable[ReplicationRecord]) -> RecordColumns:
        """The columns of `records` (a :class:`RecordColumns` is returned as it is)."""
        if isinstance(records, RecordColumns):
            return records
        rows = list(records)
        for r in rows:
            if not isinstance(r, ReplicationRecord):
                raise TypeError(f"expected ReplicationRecord, got {type(r).__name__}")
        return cls(
            {name: [getattr(r, name) for r in rows] for name in REPLICATION_FIELDS}, len(rows)
        )

    @classmethod
    def concat(cls, parts: Sequence[RecordColumns]) -> RecordColumns:
        """The rows of `parts`, one after the other (one part is returned as it is)."""
        if len(parts) == 1:
            return parts[0]
        if not parts:
            return cls.from_records([])
        cols: dict[str, Any] = {}
        for name in REPLICATION_FIELDS:
            vals = [p._cols[name] for p in parts]
            first = vals[0]
            const = not isinstance(first, np.ndarray) and all(
                not isinstance(v, np.ndarray) and _same_value(v, first) for v in vals
            )
            cols[name] = first if const else np.concatenate([p.column(name) for p in parts])
        return cls(cols, sum(len(p) for p in parts))

    def take(self, order: Any) -> RecordColumns:
        """The rows at the indices `order` (an integer array or list), in that order."""
        idx = np.asarray(order, dtype=np.intp)
        if idx.ndim != 1:
            raise ValueError("take: order must be one-dimensional")
        cols = {k: v[idx] if isinstance(v, np.ndarray) else v for k, v in self._cols.items()}
        return RecordColumns(cols, idx.shape[0])

    def sorted_by_replication(self) -> RecordColumns:
        """The rows in increasing ``replication`` (stable; itself when already sorted)."""
        rep = self.column("replication")
        if rep.size < 2 or bool((rep[1:] >= rep[:-1]).all()):
            return self
        return self.take(np.argsort(rep, kind="stable"))

    def column(self, name: str) -> NDArray[Any]:
        """The values of field `name`, one per row (a read-only array).

        Raises
        ------
        KeyError
            If `name` is not a field of :data:`REPLICATION_FIELDS`.
        """
        v = self._cols[name]
        if isinstance(v, np.ndarray):
            out = v.view()
        else:
            out = np.full(self._n, v, dtype=_DTYPES[_FIELD_TYPES[name]])
        out.flags.writeable = False
        return out

    def table(self) -> pa.Table:
        """The rows as a table with :data:`REPLICATION_SCHEMA` (as :func:`records_table`)."""
        arrays = [
            pa.array(self.column(name), type=field.type)
            for name, field in zip(REPLICATION_FIELDS, REPLICATION_SCHEMA, strict=True)
        ]
        return pa.Table.from_arrays(arrays, schema=REPLICATION_SCHEMA)

    def __len__(self) -> int:
        return self._n

    @overload
    def __getitem__(self, index: int) -> ReplicationRecord: ...

    @overload
    def __getitem__(self, index: slice) -> RecordColumns: ...

    def __getitem__(self, index: int | slice) -> ReplicationRecord | RecordColumns:
        if isinstance(index, slice):
            rows = range(self._n)[index]
            cols = {k: v[index] if isinstance(v, np.ndarray) else v for k, v in self._cols.items()}
            return RecordColumns(cols, len(rows))
        i = operator.index(index)
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError(f"record index {index} out of range for {self._n} records")
        return ReplicationRecord(*(_cell(v, i) for v in self._cols.values()))

    def __iter__(self) -> Iterator[ReplicationRecord]:
        for lo in range(0, self._n, _ITER_BLOCK):
            hi = min(lo + _ITER_BLOCK, self._n)
            cols = [
                v[lo:hi].tolist() if isinstance(v, np.ndarray) else [v] * (hi - lo)
                for v in self._cols.values()
            ]
            yield from map(ReplicationRecord, *cols)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence) or isinstance(other, str | bytes):
            return NotImplemented
        if len(other) != self._n:
            return False
        if isinstance(other, RecordColumns):
            return all(
                np.array_equal(self.column(k), other.column(k), equal_nan=_FIELD_TYPES[k] is float)
                for k in REPLICATION_FIELDS
            )
        return all(
            isinstance(b, ReplicationRecord)
            and all(_same_value(getattr(a, k), getattr(b, k)) for k in REPLICATION_FIELDS)
            for a, b in zip(self, other, strict=True)
        )

    __hash__ = None  # type: ignore[assignment]  # mutable-free but compared by value

    def __reduce__(self) -> tuple[Any, ...]:
        cols = {k: _packed(v) if isinstance(v, np.ndarray) else v for k, v in self._cols.items()}
        return (RecordColumns, (cols, self._n))

    def __repr__(self) -> str:
        if not self._n:
            return "RecordColumns(0 records)"
        rep = self.column("replication")
        engines = sorted(set(self.column("engine").tolist()))
        return (
            f"RecordColumns({self._n} records, replications {int(rep.min())}..{int(rep.max())}, "
            f"engine {', '.join(engines)})"
        )


def sorted_by_replication(records: Iterable[ReplicationRecord]) -> Sequence[ReplicationRecord]:
    """`records` in increasing ``replication`` order (columns stay columns)."""
    if isinstance(records, RecordColumns):
        return records.sorted_by_replication()
    return sorted(records, key=lambda r: r.replication)


def replication_indices(records: Iterable[ReplicationRecord]) -> NDArray[np.int64]:
    """The ``replication`` of each record, in order, without building columnar records."""
    if isinstance(records, RecordColumns):
        return records.column("replication")
    return np.fromiter((r.replication for r in records), dtype=np.int64)
