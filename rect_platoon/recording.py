"""Run records: trajectories.csv, obstacles.csv and summary.json, written as the run goes
(or trajectories.parquet and obstacles.parquet, the same columns: ``Recorder(format=...)``).

Column schema (units in the names; angles in radians, counter-clockwise from +x; positions are
rectangle centres):

trajectories.csv: time_s, agent_id, x_m, y_m, heading_rad, length_m, width_m,
    ref_x_m, ref_y_m, ref_heading_rad (q_id, the reference tracked now),
    form_x_m, form_y_m, form_heading_rad (q_if, the formation reference),
    mode (tracking / escaping / yielding), min_agent_gap_m, min_obstacle_gap_m
    (the agent's least gap to the other agents in range, its communication range or theirs,
    and to the obstacles within its sensing range, at that time; empty when there is none:
    anything farther is at least R_i - r_i - r_max, nu_i - r_i away).
obstacles.csv: time_s, obstacle_id, kind (rect or circle), x_m, y_m, heading_rad, length_m,
    width_m, radius_m (empty where the kind has none), source.

Numbers are rounded to 9 decimals (as Python's ``round``) and written in decimal notation
with at most 9 decimals and no trailing zeros (3.0, 0.00000015, -0.0): below 10^6 in
magnitude that is the shortest decimal that reads back as the same double; from 10^6 on (16
and more significant digits) a number is written as Python's ``repr`` writes it (1e+16).
Non-finite values are empty cells (nulls in Parquet). A text cell is quoted only when it holds
a comma, a quote or a line end (RFC 4180). Each step's rows are formatted at once: the CSV by
one compiled loop over the step's cells (:func:`_csv_rows`), Parquet by Arrow.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from .core.kernels import HAVE_NUMBA

TRAJECTORY_COLUMNS = (
    "time_s",
    "agent_id",
    "x_m",
    "y_m",
    "heading_rad",
    "length_m",
    "width_m",
    "ref_x_m",
    "ref_y_m",
    "ref_heading_rad",
    "form_x_m",
    "form_y_m",
    "form_heading_rad",
    "mode",
    "min_agent_gap_m",
    "min_obstacle_gap_m",
)
OBSTACLE_COLUMNS = (
    "time_s",
    "obstacle_id",
    "kind",
    "x_m",
    "y_m",
    "heading_rad",
    "length_m",
    "width_m",
    "radius_m",
    "source",
)


FORMATS = ("csv", "parquet")
# Parquet: a part file is written when this many rows are waiting, or this long after the last
PARQUET_PART_ROWS = 1 << 17
PARQUET_PART_WALL_S = 1.0
_SPLIT = 134217729.0  # 2**27 + 1, Veltkamp's splitter for float64
_E9_HI = 1e9 * _SPLIT - (1e9 * _SPLIT - 1e9)
_E9_LO = 1e9 - _E9_HI
_EXACT_LIMIT = 2.0**52 / 1e9  # beyond it x * 1e9 is past the integers rint can tell apart


def round9(values) -> np.ndarray:
    """``round(v, 9)`` of each value, exactly as Python's round does (correctly rounded, ties
    to even), but over an array at once; NaN and infinities pass through.

    np.round(v, 9) rounds v * 1e9 after that product was itself rounded, and so differs from
    Python's round in the last place about once in 10^5 values: the product's rounding error
    e is recovered exactly (Dekker's two-product) and decides the cases where the rounded
    product sits exactly half-way between two integers. k / 1e9 is then the double nearest
    the decimal k * 10^-9, which is what Python's round returns.
    """
    shape = np.shape(values)
    x = np.asarray(values, dtype=float).reshape(-1)
    if HAVE_NUMBA:  # the same arithmetic, value by value (_nines), in one compiled loop
        out = np.empty(len(x))
        _round9_into(np.ascontiguousarray(x), out)
        big = ~(np.abs(x) < _EXACT_LIMIT) & np.isfinite(x)
        if big.any():
            out[big] = [round(v, 9) for v in x[big].tolist()]
        return out.reshape(shape)
    with np.errstate(invalid="ignore", over="ignore"):
        p = x * 1e9
        xh = x * _SPLIT - (x * _SPLIT - x)
        xl = x - xh
        e = ((xh * _E9_HI - p) + xh * _E9_LO + xl * _E9_HI) + xl * _E9_LO  # p + e = x * 1e9
        k = np.rint(p)
        d = p - k
        k = np.where((d == 0.5) & (e > 0), k + 1, np.where((d == -0.5) & (e < 0), k - 1, k))
        out = k / 1e9
    big = ~(np.abs(x) < _EXACT_LIMIT) & np.isfinite(x)
    if big.any():  # 4500 km from the origin and more: rare, the plain way
        out[big] = [round(v, 9) for v in x[big].tolist()]
    nonfinite = ~np.isfinite(x)
    out[nonfinite] = x[nonfinite]
    return out.reshape(shape)


# CSV cells: numbers below this magnitude are written in fixed notation by _csv_rows (at most
# 6 + 9 digits: the shortest decimal of the double); from it on by Python's repr
_CSV_FIXED_LIMIT = 1e6
_COMMA, _NEWLINE, _MINUS, _DOT, _ZERO = 44, 10, 45, 46, 48


_PAIRS = np.frombuffer("".join(f"{k:02d}" for k in range(100)).encode(), dtype=np.uint8)


def _nines(x):
    """The integer k = round(|x| 10^9) (ties to even) of a finite x with |x| < _EXACT_LIMIT,
    exactly as round9's numpy path finds it (the product's error recovered by Dekker's
    two-product; the arithmetic is symmetric in the sign)."""
    x = abs(x)
    p = x * 1e9
    xh = x * _SPLIT - (x * _SPLIT - x)
    xl = x - xh
    e = ((xh * _E9_HI - p) + xh * _E9_LO + xl * _E9_HI) + xl * _E9_LO
    k = np.rint(p)
    d = p - k
    if d == 0.5 and e > 0:
        k += 1.0
    elif d == -0.5 and e < 0:
        k -= 1.0
    return np.int64(k)


def _round9_into(x, out):
    """round9 of each finite x below _EXACT_LIMIT (a negative one that rounds to 0 gives
    -0.0); the others are copied (round9 mends the big ones)."""
    for m in range(x.shape[0]):
        v = x[m]
        if abs(v) < _EXACT_LIMIT:
            out[m] = math.copysign(_nines(v) / 1e9, v)
        else:
            out[m] = v


def _write_fixed(x, out, p, pairs):
    """round(x, 9) of a finite x with |x| < 1e6 in decimal notation at out[p:]: its sign (a
    negative x that rounds to 0 gives -0.0, as Python's round does), the integer digits, ".",
    the decimals without trailing zeros (at least one); ``pairs`` are the texts 00-99. The
    rounded value is the double nearest k 10^-9 (k = |x| 10^9 rounded; below 2^53: exact), so
    the text k 10^-9 reads back as it; with at most 15 significant digits no shorter decimal
    does (two decimals of 15 digits or fewer are never the same double). Returns the end."""
    if math.copysign(1.0, x) < 0:
        out[p] = _MINUS
        p += 1
    # unsigned: a division by a constant is then a multiply and a shift, no sign fix-up
    k = np.uint64(_nines(x))
    whole = k // np.uint64(1000000000)
    frac = k - whole * np.uint64(1000000000)
    if whole < 10:
        out[p] = _ZERO + whole
        p += 1
    else:
        digits = 2
        t = whole // np.uint64(100)
        while t > 0:
            digits += 1
            t //= np.uint64(10)
        e = p + digits
        while whole >= 10:  # two digits at a time, from the right
            r = whole % np.uint64(100)
            whole //= np.uint64(100)
            e -= 2
            out[e], out[e + 1] = pairs[2 * r], pairs[2 * r + 1]
        if e > p:
            out[p] = _ZERO + whole
        p += digits
    out[p] = _DOT
    if frac == 0:
        out[p + 1] = _ZERO
        return p + 2
    # the nine decimals as 4 + 5 digits, each half in pairs (independent of each other),
    # then the trailing zeros dropped
    hi = frac // np.uint64(100000)
    lo = frac - hi * np.uint64(100000)
    h1 = hi // np.uint64(100)
    h2 = hi - h1 * np.uint64(100)
    l1 = lo // np.uint64(1000)
    l3 = lo - l1 * np.uint64(1000)
    l2 = l3 // np.uint64(10)
    out[p + 1], out[p + 2] = pairs[2 * h1], pairs[2 * h1 + 1]
    out[p + 3], out[p + 4] = pairs[2 * h2], pairs[2 * h2 + 1]
    out[p + 5], out[p + 6] = pairs[2 * l1], pairs[2 * l1 + 1]
    out[p + 7], out[p + 8] = pairs[2 * l2], pairs[2 * l2 + 1]
    out[p + 9] = _ZERO + (l3 - l2 * np.uint64(10))
    e = p + 9
    while out[e] == _ZERO:
        e -= 1
    return e + 1


def _csv_rows(values, is_text, index, text_data, text_start, text_end, big_cell, big_data,
              big_start, pairs, out):  # fmt: skip
    """One step's CSV rows into ``out`` (uint8, large enough); returns the bytes written.

    Column c of ncols is numeric (``index[c]`` its row of ``values`` (C, n)) or,
    where ``is_text[c]``, text: row i's cell is text_data[text_start[t, i]:text_end[t, i]]
    with t = ``index[c]`` (escaped already). Numeric cells listed in ``big_cell`` (row-major
    cell numbers i * ncols + c, ascending) are written as big_data[big_start[b]:big_start[b +
    1]]; other finite ones by _write_fixed; non-finite ones are empty."""
    n = values.shape[1]
    ncols = is_text.shape[0]
    p = 0
    b = 0
    for i in range(n):
        for c in range(ncols):
            if is_text[c]:
                t = index[c]
                for q in range(text_start[t, i], text_end[t, i]):
                    out[p] = text_data[q]
                    p += 1
            elif b < big_cell.shape[0] and big_cell[b] == i * ncols + c:
                for q in range(big_start[b], big_start[b + 1]):
                    out[p] = big_data[q]
                    p += 1
                b += 1
            else:
                v = values[index[c], i]
                if abs(v) < _CSV_FIXED_LIMIT:  # finite (NaN and inf fail it) and small
                    p = _write_fixed(v, out, p, pairs)
            out[p] = _COMMA if c < ncols - 1 else _NEWLINE
            p += 1
    return p


if HAVE_NUMBA:
    import numba

    _nines = numba.njit(cache=True, nogil=True)(_nines)
    _round9_into = numba.njit(cache=True, nogil=True)(_round9_into)
    # inlined into _csv_rows: a call of a compiled function with array arguments takes and
    # drops a reference to each (atomic counts), about 7 % of the row writer's time
    _write_fixed = numba.njit(cache=True, nogil=True, inline="always")(_write_fixed)
    _csv_rows = numba.njit(cache=True, nogil=True)(_csv_rows)


class _CsvText:
    """A text column for _csv_rows: the cells' escaped bytes, row i's cell data[start[i]:
    end[i]] (rows may share bytes: a mode is stored once)."""

    def __init__(self, data: bytes, start, end):
        self.data, self.start, self.end = data, start, end

    @classmethod
    def of(cls, values):
        """The column of str values, each quoted where it must be."""
        data = [_csv_field(str(v)).encode() for v in values]
        size = np.array([len(d) for d in data], dtype=np.int64)
        end = np.cumsum(size)
        return cls(b"".join(data), end - size, end)


def _csv_field(text: str) -> str:
    """A text cell as CSV writes it: bare, or quoted (quotes doubled) where it holds a comma,
    a quote or a line end."""
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def _csv_block(columns, numbers, texts: dict) -> bytes:
    """One step's rows as CSV text: ``numbers`` (C, n) are the numeric columns in the
    schema's order, ``texts`` the text columns by name (_CsvText)."""
    c, n = numbers.shape
    if n == 0:
        return b""
    values = np.ascontiguousarray(numbers, dtype=np.float64)
    big = np.abs(values) >= _CSV_FIXED_LIMIT
    big &= np.isfinite(values)
    is_text = np.array([name in texts for name in columns])
    index = np.cumsum(~is_text) - 1  # a numeric column's row in values
    names = [name for name in columns if name in texts]
    index[is_text] = np.arange(len(names))
    parts = [texts[name] for name in names]
    offsets = np.cumsum([0] + [len(t.data) for t in parts[:-1]], dtype=np.int64)
    text_start = np.array([t.start + o for t, o in zip(parts, offsets)], np.int64).reshape(-1, n)
    text_end = np.array([t.end + o for t, o in zip(parts, offsets)], np.int64).reshape(-1, n)
    text_data = np.frombuffer(b"".join(t.data for t in parts) or b" ", dtype=np.uint8)
    big_cell = np.zeros(0, dtype=np.int64)
    # (read-only like the bytes of big values: one compiled signature, not two)
    big_data, big_start = np.frombuffer(b" ", dtype=np.uint8), np.zeros(1, dtype=np.int64)
    if big.any():  # 1000 km from the origin and more: rare, Python's repr
        row, i = np.nonzero(big)
        col = np.flatnonzero(~is_text)[row]
        order = np.argsort(i * len(columns) + col)
        big_cell = (i * len(columns) + col)[order]
        reprs = [repr(round(v, 9)).encode() for v in values[row[order], i[order]].tolist()]
        big_data = np.frombuffer(b"".join(reprs), dtype=np.uint8)
        big_start = np.cumsum([0] + [len(r) for r in reprs], dtype=np.int64)
    size = n * (18 * c + len(columns)) + int((text_end - text_start).sum()) + len(big_data)
    out = np.empty(size, dtype=np.uint8)
    end = _csv_rows(values, is_text, index, text_data, text_start, text_end, big_cell,
                    big_data, big_start, _PAIRS, out)  # fmt: skip
    return out[:end].tobytes()


def _step_table(columns, numbers, texts: dict):
    """One step's rows as an Arrow table: ``numbers`` (C, n) are the numeric columns in the
    schema's order, ``texts`` the text columns by name (Arrow arrays). The numbers are rounded
    and converted as one block (a few Arrow calls a step, whatever C): float64, null where not
    finite."""
    import pyarrow as pa

    c, n = numbers.shape
    flat = round9(numbers).reshape(-1)
    block = _arrow(flat, np.isfinite(flat))
    parts = iter([block.slice(k * n, n) for k in range(c)])
    return pa.Table.from_arrays(
        [texts[name] if name in texts else next(parts) for name in columns], names=list(columns)
    )


_MODES = ("tracking", "escaping", "yielding")


def _mode_index(mode):
    """Each mode's place in _MODES, or None when a mode is not one of them."""
    mode = np.asarray(mode)
    index = np.full(mode.shape, -1)
    # most agents track: the other modes are looked for among the rest only (a comparison
    # of an object array is a Python call per element, 20 us at n = 1000)
    tracking = mode == _MODES[0]
    index[tracking] = 0
    rest = np.flatnonzero(~tracking)
    if rest.size:
        others = mode[rest]
        for k, m in enumerate(_MODES[1:], start=1):
            index[rest[others == m]] = k
    return None if (index < 0).any() else index


def _modes(mode):
    """The mode column (Arrow); the controller's three modes are looked up, not converted."""
    index = _mode_index(mode)
    if index is None:
        return _texts(np.asarray(mode).tolist())
    return _texts(_MODES).take(_arrow(index.astype(np.int64)))


_CSV_MODES = np.cumsum([0] + [len(m) for m in _MODES], dtype=np.int64)  # each mode's offset


def _csv_modes(mode):
    """The mode column (CSV): the three modes' bytes once, each row pointing at its own."""
    index = _mode_index(mode)
    if index is None:
        return _CsvText.of(np.asarray(mode).tolist())
    return _CsvText("".join(_MODES).encode(), _CSV_MODES[index], _CSV_MODES[index + 1])


# Arrow arrays are made from their buffers: pa.array imports pandas the first time it is
# called (0.2-0.4 s), and neither runner imports pandas otherwise.
def _arrow(values: np.ndarray, valid: np.ndarray | None = None):
    """A numeric Arrow array over a numpy array's memory; ``valid`` (bool) marks non-nulls."""
    import pyarrow as pa

    values = np.ascontiguousarray(values)
    bitmap = None
    if valid is not None and not valid.all():
        bitmap = pa.py_buffer(np.packbits(valid, bitorder="little"))
    kind = pa.from_numpy_dtype(values.dtype)
    data = np.packbits(values, bitorder="little") if values.dtype == bool else values
    return pa.Array.from_buffers(kind, len(values), [bitmap, pa.py_buffer(data)])


def _texts(values):
    """A string Arrow array of str values."""
    import pyarrow as pa

    data = [str(v).encode() for v in values]
    offsets = np.zeros(len(data) + 1, dtype=np.int32)
    np.cumsum([len(b) for b in data], out=offsets[1:])
    buffers = [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(data))]
    return pa.Array.from_buffers(pa.string(), len(data), buffers)


class _CsvSink:
    """A CSV file: the header, then each step's rows (their text made by _csv_block) appended
    in one write and flushed, so that what was recorded is on disk step by step. Lines end in
    "\\n"."""

    def __init__(self, path: Path, columns):
        self.f = open(path, "wb")
        self.f.write((",".join(columns) + "\n").encode())
        self.f.flush()

    text = staticmethod(_CsvText.of)
    modes = staticmethod(_csv_modes)

    def write(self, columns, numbers, texts: dict) -> None:
        if numbers.shape[1]:
            self.f.write(_csv_block(columns, numbers, texts))
            self.f.flush()

    def close(self) -> None:
        self.f.close()


class _ParquetSink:
    """A Parquet dataset: a folder NAME.parquet of part files part-00000.parquet, ... (one
    row group each), read back by pandas, pyarrow, Dask, DuckDB or Polars as one table.

    Rows wait in memory and a part is written whole (every row of the steps since the last
    part) at the end of a step once PARQUET_PART_ROWS rows wait or PARQUET_PART_WALL_S of wall
    time has passed since the last part, and at close; a part is written under a hidden name
    (readers skip names starting with ".") and renamed when complete. A run that ends in any
    way the process survives (its end, Ctrl-C, an exception) closes the recorder and keeps
    every step; a killed process (SIGKILL, power loss) keeps every part written before, and
    loses the steps recorded since the last part: at most about one second of wall time.
    """

    text = staticmethod(_texts)
    modes = staticmethod(_modes)

    def __init__(self, path: Path, schema):
        self.dir = path
        self.clear(path)  # a folder reused for a new run
        self.dir.mkdir(parents=True, exist_ok=True)
        self.schema = schema
        self.tables: list = []
        self.rows = 0
        self.parts = 0
        self.last = time.monotonic()

    def write(self, columns, numbers, texts: dict) -> None:
        if numbers.shape[1]:
            self.tables.append(_step_table(columns, numbers, texts))
            self.rows += numbers.shape[1]
        if self.rows >= PARQUET_PART_ROWS or time.monotonic() - self.last >= PARQUET_PART_WALL_S:
            self.flush()

    def flush(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.last = time.monotonic()
        if not self.tables and self.parts:
            return
        # the first part is written even when empty: a run with no rows still has its schema
        # (from no batches: Schema.empty_table imports pandas, 0.3-0.5 s)
        table = (
            pa.concat_tables(self.tables) if self.tables else pa.Table.from_batches([], self.schema)
        )
        name = f"part-{self.parts:05d}.parquet"
        tmp = self.dir / f".{name}.tmp"
        # a column's dictionary gives up at 16 KiB (2,048 distinct numbers) instead of Arrow's
        # 1 MiB: a column of poses then goes plain after a few thousand values, not after
        # 131,000 (it made a part three times as dear to write: 88 against 35 ms), and one
        # with few values (texts, time, sizes) keeps its dictionary
        pq.write_table(
            table, tmp, row_group_size=max(table.num_rows, 1), dictionary_pagesize_limit=1 << 14
        )
        tmp.replace(self.dir / name)
        self.parts += 1
        self.tables, self.rows = [], 0

    def close(self) -> None:
        self.flush()

    @staticmethod
    def clear(path: Path) -> None:
        """Remove the part files (finished or not) of a table folder, and the folder if that
        leaves it empty."""
        if path.is_dir():
            for old in [*path.glob("part-*.parquet"), *path.glob(".part-*.parquet.tmp")]:
                old.unlink()
            if not any(path.iterdir()):
                path.rmdir()


_TEXT_COLUMNS = {"agent_id", "mode", "obstacle_id", "kind", "source"}


def _schema(columns):
    import pyarrow as pa

    return pa.schema([(c, pa.string() if c in _TEXT_COLUMNS else pa.float64()) for c in columns])


def _remove_records(out_dir: Path, fmt: str) -> None:
    """An earlier run's records in ``fmt`` in the folder a new run records into (in the other
    format): the new run replaces them, as it replaces files of its own format, so that the
    folder holds one run."""
    for name in ("trajectories", "obstacles"):
        if fmt == "csv":
            (out_dir / f"{name}.csv").unlink(missing_ok=True)
        else:
            _ParquetSink.clear(out_dir / f"{name}.parquet")


class Recorder:
    """Writes one row per agent (and per obstacle) per recorded step, to disk as it goes.

    ``format``: "csv" (trajectories.csv and obstacles.csv, flushed every step) or "parquet"
    (trajectories.parquet and obstacles.parquet, folders of part files; see _ParquetSink).
    Every number is rounded to 9 decimals (Python's round) and written as the shortest text
    that reads back as the same double; non-finite values are empty cells (Parquet: nulls).
    """

    def __init__(self, out_dir, agent_ids=(), format: str = "csv"):
        if format not in FORMATS:
            raise ValueError(f"format: expected one of {', '.join(FORMATS)}, got {format!r}")
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.agent_ids = list(agent_ids)
        self.format = format
        self._traj_schema = _schema(TRAJECTORY_COLUMNS)
        self._obs_schema = _schema(OBSTACLE_COLUMNS)
        _remove_records(self.out_dir, "parquet" if format == "csv" else "csv")
        if format == "csv":
            # the compiled row writer is loaded now (from numba's cache: about 0.3 s), not in
            # the first step
            _csv_block(("t", "id"), np.zeros((1, 1)), {"id": _CsvText.of(["warm-up"])})
            self._traj = _CsvSink(self.out_dir / "trajectories.csv", TRAJECTORY_COLUMNS)
            self._obs = _CsvSink(self.out_dir / "obstacles.csv", OBSTACLE_COLUMNS)
        else:
            self._traj = _ParquetSink(self.out_dir / "trajectories.parquet", self._traj_schema)
            self._obs = _ParquetSink(self.out_dir / "obstacles.parquet", self._obs_schema)
        self._ids_key: list | None = None  # the last step's ids and their column
        self._ids_col = None

    def _ids(self, ids):
        """The id column, made again only when the ids change."""
        ids = ids if isinstance(ids, list) else list(ids)
        if ids != self._ids_key:
            self._ids_key = list(ids)
            self._ids_col = self._traj.text(ids)
        return self._ids_col

    def record(
        self,
        t,
        q,
        length,
        width,
        q_ref,
        q_form,
        mode,
        agent_gap,
        obstacle_gap,
        obstacles,
        agent_ids=None,
    ) -> None:
        """One row per agent at time t (``agent_ids``: who they are now, when agents come and
        go; default the ids given at construction), and one per obstacle."""
        ids = self.agent_ids if agent_ids is None else agent_ids
        n = len(ids)
        # the numeric columns in the schema's order: time, pose, size, q_id, q_if, gaps
        numbers = np.empty((14, n))
        numbers[0] = t
        for k, a in enumerate((q, q_ref, q_form)):
            numbers[[1, 2, 3, 6, 7, 8, 9, 10, 11][3 * k : 3 * k + 3]] = np.reshape(a, (n, 3)).T
        numbers[4], numbers[5], numbers[12], numbers[13] = length, width, agent_gap, obstacle_gap
        texts = {"agent_id": self._ids(ids), "mode": self._traj.modes(mode)}
        # one write per file and step: an interrupt lands between steps, not mid-step
        self._traj.write(TRAJECTORY_COLUMNS, numbers, texts)
        self._obstacle_rows(t, obstacles)

    def _obstacle_rows(self, t, obstacles):
        r = np.asarray(obstacles.rects, dtype=float).reshape(-1, 5)
        c = np.asarray(obstacles.circles, dtype=float).reshape(-1, 3)
        m, k = len(r), len(c)
        if m + k == 0:  # nothing to write; a Parquet sink may still be due a part
            self._obs.write(OBSTACLE_COLUMNS, np.empty((len(OBSTACLE_COLUMNS) - 3, 0)), {})
            return
        # rects, then circles: x, y, heading, length, width, radius (NaN where none)
        values = np.full((m + k, 6), np.nan)
        values[:m, :5] = r
        values[m:, :2], values[m:, 5] = c[:, :2], c[:, 2]
        texts = [
            list(obstacles.rect_ids) + list(obstacles.circle_ids),
            ["rect"] * m + ["circle"] * k,
            list(obstacles.rect_sources) + list(obstacles.circle_sources),
        ]
        numbers = np.column_stack([np.full(m + k, t), values]).T
        names = {"obstacle_id": texts[0], "kind": texts[1], "source": texts[2]}
        self._obs.write(
            OBSTACLE_COLUMNS, numbers, {name: self._obs.text(v) for name, v in names.items()}
        )

    def record_command(self, t, q, agents, cmd, obstacles, agent_ids=None) -> None:
        """:meth:`record` of a controller's Command at (t, q): references, modes and gaps."""
        self.record(
            t,
            q,
            agents.length_m,
            agents.width_m,
            cmd.q_ref,
            cmd.q_formation,
            cmd.mode,
            cmd.agent_gap_m,
            cmd.obstacle_gap_m,
            obstacles,
            agent_ids=agent_ids,
        )

    def close(self) -> None:
        self._traj.close()
        self._obs.close()

    def write_summary(self, summary: dict) -> None:
        write_summary(self.out_dir, summary)


def json_safe(value):
    """``value`` as strict JSON can hold it: NaN and infinities become None (null), numpy
    scalars and arrays become Python numbers and lists, tuples become lists; anything else
    that JSON has no type for becomes its ``str``."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in value]
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if np.isfinite(v) else None
    return str(value)


def write_summary(out_dir, summary: dict) -> None:
    """summary.json, written whole or not at all (a temporary file, then a rename).

    Always strict JSON (``allow_nan=False``): a non-finite number is written as null.
    """
    text = json.dumps(json_safe(summary), indent=2, sort_keys=True, allow_nan=False)
    tmp = Path(out_dir) / "summary.json.tmp"
    tmp.write_text(text + "\n")
    tmp.replace(Path(out_dir) / "summary.json")
