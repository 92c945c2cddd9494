"""A recorded run, read back from its folder (or a trajectories CSV) and checked.

The schema is :mod:`rect_platoon.recording`'s; any backend that writes it (the kinematic
runner, the SUMO bridge, the plug-in) and any old run folder load the same way. Everything
wrong with the input is a :class:`RunFolderError` whose message is ``<path>: <what is wrong>``,
so the command line can print it as one line.

The arrays of a :class:`Run` are indexed ``[time, agent]``: shape (T, N) or (T, N, 3) for a
pose ``x_m, y_m, heading_rad`` (centre, radians counter-clockwise from +x). An agent absent at
a time (a SUMO vehicle that has not entered yet) has NaN there and mode ``""``.
"""

from __future__ import annotations

import io
import json
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..outcome import STATUSES
from ..recording import OBSTACLE_COLUMNS, TRAJECTORY_COLUMNS

MODES = ("tracking", "escaping", "yielding")
_TEXT_COLUMNS = {"agent_id", "mode", "obstacle_id", "kind", "source"}
# columns that may be empty in a row: the gaps when there is nothing to be near
_OPTIONAL_VALUES = {"min_agent_gap_m", "min_obstacle_gap_m"}
_OBSTACLE_KIND_VALUES = {
    "rect": ("x_m", "y_m", "heading_rad", "length_m", "width_m"),
    "circle": ("x_m", "y_m", "radius_m"),
}


class RunFolderError(ValueError):
    """Input that is not a usable run; the message is ``<path>: <what is wrong>``."""


class DamagedRunWarning(UserWarning):
    """A run folder read in part: the whole steps before a cut-off last line or an incomplete
    last step (as a run killed while writing leaves it). The message is ``<path>: <what>``."""


# summary.json keys the analysis uses, and the JSON types they must have (null is allowed)
_SUMMARY_TYPES = {
    "scenario": (str,),
    "scenario_file": (str,),
    "net_file": (str,),
    "backend": (str,),
    "status": (str,),
    "error": (str,),
    "seed": (int,),
    "n_agents": (int,),
    "steps": (int,),
    "substeps": (int,),
    "step_s": (int, float),
    "duration_s": (int, float),
    "end_time_s": (int, float),
    "formation_time_s": (int, float),
    "min_agent_gap_m": (int, float),
    "min_obstacle_gap_m": (int, float),
    "final_max_position_error_m": (int, float),
    "final_max_heading_error_rad": (int, float),
    "wall_time_s": (int, float),
    "interrupted": (bool,),
}
_TYPE_NAMES = {str: "a string", int: "an integer", float: "a number", bool: "true or false"}


@dataclass(frozen=True, eq=False)
class Run:
    """One run's records as arrays, with the frames they came from.

    Attributes
    ----------
    path : the run folder (for a bare CSV, the folder it is in)
    name : the scenario's name (summary.json), else the folder's name
    time_s : (T,) recorded times, increasing
    agent_ids : the N agents, in order of first appearance
    q, q_ref, q_form : (T, N, 3) pose, q_id (the reference tracked then) and q_if
    length_m, width_m : (T, N) the rectangles' sizes
    mode : (T, N) str, tracking / escaping / yielding ("" where absent)
    agent_gap_m, obstacle_gap_m : (T, N) each agent's least gap then (NaN where none)
    trajectories, obstacles : the checked CSV frames
    summary : summary.json ({} when there is none)
    """

    path: Path
    name: str
    time_s: np.ndarray
    agent_ids: tuple[str, ...]
    q: np.ndarray
    q_ref: np.ndarray
    q_form: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray
    mode: np.ndarray
    agent_gap_m: np.ndarray
    obstacle_gap_m: np.ndarray
    trajectories: pd.DataFrame = field(repr=False)
    obstacles: pd.DataFrame = field(repr=False)
    summary: dict = field(repr=False)

    @property
    def n_agents(self) -> int:
        return len(self.agent_ids)

    @property
    def present(self) -> np.ndarray:
        """(T, N) bool: the agent has a row at that time."""
        return np.isfinite(self.q[:, :, 0])

    @property
    def backend(self) -> str:
        return str(self.summary.get("backend", "unknown"))

    def to_frame(self) -> pd.DataFrame:
        """trajectories.csv as a DataFrame (a copy; the schema's columns and order)."""
        return self.trajectories.copy()

    def obstacles_at(self, t_s: float) -> pd.DataFrame:
        """The obstacle rows recorded at the recorded time nearest ``t_s``."""
        if self.obstacles.empty:
            return self.obstacles
        times = self.obstacles["time_s"].to_numpy()
        nearest = times[np.argmin(np.abs(times - t_s))]
        return self.obstacles[times == nearest]

    def index_at(self, t_s: float) -> int:
        """Index of the recorded time nearest ``t_s``."""
        return int(np.argmin(np.abs(self.time_s - t_s)))

    @property
    def scenario_file(self) -> Path | None:
        """The scenario file the run was made from, if it can still be found."""
        name = self.summary.get("scenario_file")
        return _find(name, [Path.cwd(), self.path, *self.path.parents[:3]]) if name else None

    @property
    def net_file(self) -> Path | None:
        """The SUMO network of a SUMO run (summary ``net_file``), if it can be found.

        An absolute path is used as it is; a relative one is looked up beside the scenario
        file first (the convention of SUMO scenario files), then the run folder, then the
        working folder.
        """
        name = self.summary.get("net_file")
        if not name:
            return None
        bases = [self.path, Path.cwd()]
        scen = self.scenario_file
        if scen is not None:
            bases.insert(0, scen.parent)
        return _find(name, bases)


def _find(name: str, bases) -> Path | None:
    p = Path(name).expanduser()
    if p.is_absolute():
        return p if p.exists() else None
    for base in bases:
        if (base / p).exists():
            return (base / p).resolve()
    return None


def load_run(source) -> Run:
    """A :class:`Run` from a run folder, a trajectories CSV, a run result or a Run.

    ``source`` may be a path (str or Path) to a run folder or to a trajectories CSV, any
    object with an ``out_dir`` attribute (the kinematic runner's ``RunResult``), a
    :class:`Run` (returned as it is), or a DataFrame in the trajectories schema.
    """
    if isinstance(source, Run):
        return source
    if isinstance(source, pd.DataFrame):
        return from_frames(source)
    if hasattr(source, "out_dir"):
        source = source.out_dir
    path = Path(source)
    # a Parquet table is a folder of part files (recording.Recorder, format "parquet")
    if path.is_dir() and path.suffix != ".parquet":
        folder, traj = path, path / "trajectories.csv"
        if not traj.exists() and (path / "trajectories.parquet").exists():
            traj = path / "trajectories.parquet"
        if not traj.exists():
            raise RunFolderError(f"{path}: not a run folder (no trajectories.csv)")
    elif path.exists():
        folder, traj = path.parent, path
    else:
        raise RunFolderError(f"{path}: no such run folder or CSV file")
    # the sibling files belong to the run only when the table has its schema name
    own = traj.stem == "trajectories"
    summary = _read_summary(folder / "summary.json") if own else {}
    ob_path = folder / ("obstacles" + traj.suffix)
    obstacles = None
    # a run that completed wrote every step whole; any other may have been cut while writing
    whole = _status(summary) == "completed"
    trajectories, damage = _read_whole_steps(traj, TRAJECTORY_COLUMNS, "agent_id", whole)
    damages = [damage]
    if own and ob_path.exists():
        # obstacles come and go between steps: only a cut-off line says a step is incomplete
        obstacles, damage = _read_whole_steps(ob_path, OBSTACLE_COLUMNS, "obstacle_id", True, True)
        damages.append(damage)
        # the obstacles of a step are written after its agents: none beyond the last agents
        late = obstacles["time_s"] > trajectories["time_s"].max()
        if late.any():
            obstacles = obstacles[~late].reset_index(drop=True)
    # absolute, so that the scenario and network files are looked up from where the run is
    run = from_frames(trajectories, obstacles, summary, folder.resolve(), traj, ob_path)
    for damage in filter(None, damages):  # said only of a run that is read: errors come first
        warnings.warn(DamagedRunWarning(damage), stacklevel=2)
    return run


def _status(summary: dict) -> str | None:
    """How the run ended: summary ``status``; for a summary older than that key, completed
    unless ``interrupted``; None without a summary."""
    if not summary:
        return None
    if summary.get("status") is not None:
        return summary["status"]
    return "interrupted" if summary.get("interrupted") else "completed"


def _read_summary(path: Path) -> dict:
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as e:
        raise RunFolderError(f"{path}: cannot read: {e}") from None
    except json.JSONDecodeError as e:
        raise RunFolderError(f"{path}: not valid JSON: {e}") from None
    if not isinstance(data, dict):
        raise RunFolderError(f"{path}: expected a JSON object, got {type(data).__name__}")
    for key, types in _SUMMARY_TYPES.items():
        value = data.get(key)
        # JSON has no integer type of its own: 3.0 is an integer, true is not a number
        ok = (
            value is None
            or (isinstance(value, types) and (bool in types or not isinstance(value, bool)))
            or (types == (int,) and isinstance(value, float) and value.is_integer())
        )
        if not ok:
            raise RunFolderError(
                f"{path}: {key}: expected {_TYPE_NAMES[types[-1]]} or null, got {value!r}"
            )
    if data.get("status") is not None and data["status"] not in STATUSES:
        raise RunFolderError(
            f"{path}: status: expected one of {', '.join(STATUSES)}, got {data['status']!r}"
        )
    return data


def _read_whole_steps(path: Path, columns, id_column, whole: bool, allow_empty=False):
    """A records CSV without what a run cut off while writing it leaves, and the one-line
    warning saying what was left out (None when nothing was): a last line without its newline,
    and (unless ``whole``, the summary saying the run completed, and no line was cut) a last
    step whose rows are a proper prefix of the step before's (the recorder writes a step's
    rows in a fixed order, so a step cut while being written lacks the rows at its end)."""
    if path.suffix == ".parquet":  # part files are written whole; a step may still be cut
        df, cut = _read_parquet(path, columns, allow_empty), 0
    else:
        df, cut = _read_csv(path, columns, allow_empty, cut_ok=True)
    dropped = None
    if cut or not whole:
        df, dropped = _drop_incomplete_last_time(df, id_column)
    said = [f"line {cut} is cut off"] if cut else []
    if dropped:
        said.append(f"the last step (time_s {dropped[0]:g}) has {dropped[1]} of {dropped[2]} rows")
    if not said:
        return df, None
    return df, (
        f"{path}: {' and '.join(said)} (a run that did not finish?); "
        f"reading the {df['time_s'].nunique()} whole steps before"
    )


def _read_csv(path: Path, columns, allow_empty: bool = False, cut_ok: bool = False):
    """The checked frame; with ``cut_ok``, (frame, number of the cut-off last line or 0)."""
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise RunFolderError(f"{path}: not a readable CSV: not UTF-8 ({e.reason})") from None
    except OSError as e:
        raise RunFolderError(f"{path}: cannot read: {e.strerror}") from None
    cut = 0
    end = text.rfind("\n") + 1
    if cut_ok and text[end:] and end:  # the last line was cut off (no newline after it)
        cut, text = text.count("\n") + 1, text[:end]
    try:
        df = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        raise RunFolderError(f"{path}: empty file (no header line)") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise RunFolderError(f"{path}: not a readable CSV: {first}") from None
    except OSError as e:
        raise RunFolderError(f"{path}: cannot read: {e.strerror}") from None
    checked = _check_columns(df, columns, path, allow_empty)
    return (checked, cut) if cut_ok else checked


def _drop_incomplete_last_time(df: pd.DataFrame, id_column: str):
    """``df`` without the rows of its last time when they are a proper prefix of the rows of
    the time before; and (that time, its rows, the rows before) when they were dropped."""
    times = df["time_s"].to_numpy()
    if len(times) == 0 or not np.isfinite(times).all():
        return df, None
    last = times == times.max()
    earlier = times[~last]
    if earlier.size == 0:
        return df, None
    before = df[id_column][times == earlier.max()].tolist()
    now = df[id_column][last].tolist()
    if len(now) < len(before) and before[: len(now)] == now:
        return df[~last].reset_index(drop=True), (float(times.max()), len(now), len(before))
    return df, None


def _read_parquet(path: Path, columns, allow_empty: bool = False) -> pd.DataFrame:
    """A Parquet table (a file, or a folder of part files as the recorder writes them)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if path.is_dir() and not any(path.glob("*.parquet")):
        raise RunFolderError(f"{path}: no Parquet part files (the run recorded none)")
    try:
        df = pq.read_table(path).to_pandas()
    except (pa.ArrowException, OSError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise RunFolderError(f"{path}: not a readable Parquet table: {first}") from None
    return _typed(df, columns, path, allow_empty)


def _typed(df: pd.DataFrame, columns, where, allow_empty: bool = False) -> pd.DataFrame:
    """``df`` itself when it already has the schema's columns and types, else a checked copy."""
    numeric = [c for c in columns if c not in _TEXT_COLUMNS]
    if list(df.columns) == list(columns) and all(df[c].dtype.kind == "f" for c in numeric):
        if df.empty and not allow_empty:
            raise RunFolderError(f"{where}: no rows (an empty run)")
        return df
    return _check_columns(df.astype(str), columns, where, allow_empty)


def _check_columns(df: pd.DataFrame, columns, where, allow_empty: bool = False) -> pd.DataFrame:
    """Exactly the schema's columns, numbers where numbers belong; a typed copy."""
    missing = [c for c in columns if c not in df.columns]
    unknown = [c for c in df.columns if c not in columns]
    problems = []
    if missing:
        problems.append("missing column" + "s" * (len(missing) > 1) + " " + ", ".join(missing))
    if unknown:
        problems.append(
            "unknown column" + "s" * (len(unknown) > 1) + " " + ", ".join(map(str, unknown))
        )
    if problems:
        raise RunFolderError(f"{where}: {'; '.join(problems)} (schema: rect_platoon.recording)")
    if df.empty and not allow_empty:
        raise RunFolderError(f"{where}: no rows (an empty run)")
    out = pd.DataFrame(index=df.index)
    for c in columns:
        raw = df[c]
        if c in _TEXT_COLUMNS:
            out[c] = raw.astype(str).str.strip()
            continue
        text = raw.astype(str).str.strip()
        # "nan" is how a DataFrame's missing value reads once turned into text
        text = text.where(~text.isin(["nan", "NaN"]), "")
        values = pd.to_numeric(text.where(text != ""), errors="coerce")
        bad = values.isna() & (text != "")
        if bad.any():
            k = int(np.flatnonzero(bad.to_numpy())[0])
            raise RunFolderError(
                f"{where}: column {c}: not a number on line {k + 2}: {text.iloc[k]!r}"
            )
        out[c] = values.astype(float)
    return out.reset_index(drop=True)


def _check_trajectory_values(tr: pd.DataFrame, where) -> None:
    required = [c for c in TRAJECTORY_COLUMNS if c not in _OPTIONAL_VALUES]
    for c in required:
        empty = tr[c].isna() if tr[c].dtype.kind == "f" else tr[c] == ""
        if empty.any():
            k = int(np.flatnonzero(empty.to_numpy())[0])
            raise RunFolderError(f"{where}: column {c}: empty on line {k + 2}")
    bad_mode = ~tr["mode"].isin(MODES)
    if bad_mode.any():
        k = int(np.flatnonzero(bad_mode.to_numpy())[0])
        raise RunFolderError(
            f"{where}: column mode: unknown value {tr['mode'].iloc[k]!r} on line {k + 2} "
            f"(expected {', '.join(MODES)})"
        )
    dup = tr.duplicated(["time_s", "agent_id"])
    if dup.any():
        k = int(np.flatnonzero(dup.to_numpy())[0])
        raise RunFolderError(
            f"{where}: agent {tr['agent_id'].iloc[k]} appears twice at time_s "
            f"{tr['time_s'].iloc[k]} (line {k + 2})"
        )


def _check_obstacle_values(ob: pd.DataFrame, where) -> None:
    for kind, need in _OBSTACLE_KIND_VALUES.items():
        rows = ob["kind"] == kind
        for c in ("time_s", *need):
            empty = rows & ob[c].isna()
            if empty.any():
                k = int(np.flatnonzero(empty.to_numpy())[0])
                raise RunFolderError(f"{where}: column {c}: empty for a {kind} on line {k + 2}")
    bad = ~ob["kind"].isin(list(_OBSTACLE_KIND_VALUES))
    if bad.any():
        k = int(np.flatnonzero(bad.to_numpy())[0])
        raise RunFolderError(
            f"{where}: column kind: unknown value {ob['kind'].iloc[k]!r} on line {k + 2} "
            "(expected rect or circle)"
        )


def from_frames(
    trajectories: pd.DataFrame,
    obstacles: pd.DataFrame | None = None,
    summary: dict | None = None,
    path=None,
    where=None,
    obstacles_where=None,
) -> Run:
    """A :class:`Run` from frames in the schema (checked the same way as files).

    ``where`` and ``obstacles_where`` name the frames in error messages.
    """
    path = Path(path) if path is not None else Path.cwd()
    where = where if where is not None else "trajectories"
    obstacles_where = obstacles_where if obstacles_where is not None else "obstacles"
    trajectories = _typed(trajectories, TRAJECTORY_COLUMNS, where)
    _check_trajectory_values(trajectories, where)
    if obstacles is None:
        obstacles = pd.DataFrame(
            {c: pd.Series(dtype=object if c in _TEXT_COLUMNS else float) for c in OBSTACLE_COLUMNS}
        )
    else:
        obstacles = _typed(obstacles, OBSTACLE_COLUMNS, obstacles_where, allow_empty=True)
        _check_obstacle_values(obstacles, obstacles_where)
    tr = trajectories.sort_values("time_s", kind="stable").reset_index(drop=True)
    t_index, times = pd.factorize(tr["time_s"], sort=True)
    a_index, agents = pd.factorize(tr["agent_id"], sort=False)
    shape = (len(times), len(agents))

    def grid(*cols):
        out = np.full(shape + (len(cols),), np.nan)
        out[t_index, a_index] = tr[list(cols)].to_numpy(dtype=float)
        return out if len(cols) > 1 else out[..., 0]

    mode = np.full(shape, "", dtype=object)
    mode[t_index, a_index] = tr["mode"].to_numpy()
    summary = dict(summary or {})
    return Run(
        path=path,
        name=str(summary.get("scenario") or path.name or "run"),
        time_s=np.asarray(times, dtype=float),
        agent_ids=tuple(str(a) for a in agents),
        q=grid("x_m", "y_m", "heading_rad"),
        q_ref=grid("ref_x_m", "ref_y_m", "ref_heading_rad"),
        q_form=grid("form_x_m", "form_y_m", "form_heading_rad"),
        length_m=grid("length_m"),
        width_m=grid("width_m"),
        mode=mode,
        agent_gap_m=grid("min_agent_gap_m"),
        obstacle_gap_m=grid("min_obstacle_gap_m"),
        trajectories=trajectories,
        obstacles=obstacles,
        summary=summary,
    )


def display_path(path: Path) -> str:
    """A path as short as it reads well: relative to the working folder when inside it."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)
