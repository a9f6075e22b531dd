"""Results on disk: one row per finished run, written as soon as the run ends.

* **CSV** (``.csv``): each row is appended and flushed as the run finishes, so
  an interrupted sweep (Ctrl-C, a killed process, a lost cluster) keeps every
  finished run. A row cut short by a kill in mid-write is dropped on reading.
  Floats are written with :func:`repr`, which reads back to the same float.
* **Parquet** (``.parquet`` or ``.pq``, needs ``pyarrow``): a Parquet file
  cannot be appended to, so rows go to a CSV journal next to it
  (``results.parquet.partial.csv``) as they finish, and are merged into the
  Parquet file when the sweep ends or is interrupted. :func:`load_results`
  reads the journal too, so nothing is lost if the merge never happened.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pfik.experiments.grid import OPTIONAL, PARAMETERS, SweepError
from pfik.experiments.run import METRICS
from pfik.planning import SCHEMA
from pfik.planning.result import LATER_STAGES

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = ["COLUMNS", "LATER_COLUMNS", "ResultWriter", "load_results", "results_format", "results_frame",
           "with_column_types"]

#: Every column of a results table, with its type: the run's identity
#: (``scene``, ``run``, ``seed``), the planner's parameters, then the measures.
COLUMNS: dict[str, type] = {"scene": str, "run": int, "seed": int, **PARAMETERS, **METRICS}

_SUFFIXES = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}


def results_format(path: str | os.PathLike[str]) -> str:
    """``"csv"`` or ``"parquet"``, from the file name.

    Examples
    --------
    >>> results_format("study.parquet"), results_format("study.csv")
    ('parquet', 'csv')
    """
    suffix = Path(path).suffix.lower()
    if suffix not in _SUFFIXES:
        raise SweepError("out", f"expected a .csv, .parquet or .pq file, got {str(path)!r}")
    return _SUFFIXES[suffix]


def _journal(path: Path) -> Path:
    return path.with_name(path.name + ".partial.csv")


def _text(value: Any) -> str:
    if value is None:
        return ""  # an optional parameter left to the planner
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, float):
        return repr(float(value))  # shortest text that reads back to the same float
    return str(value)


def _complete_text(path: Path) -> str:
    """The file's text up to its last complete line (a kill can leave half a row)."""
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    return text


def results_frame(rows: list[dict[str, Any]] | None = None) -> pd.DataFrame:
    """A results table of ``rows`` (dicts with every column), with the columns' types."""
    import pandas as pd

    df = pd.DataFrame(rows or [], columns=list(COLUMNS))
    return with_column_types(df)


def with_column_types(df: pd.DataFrame) -> pd.DataFrame:
    """Columns converted to the schema's types (ints stay ints, bools bools)."""
    kinds = {str: "str", int: "int64", float: "float64", bool: "bool"}
    # Optional parameters hold None as a missing value: NaN for floats, pandas' nullable types otherwise.
    nullable = {str: "str", int: "Int64", float: "float64", bool: "boolean"}
    return df.astype({name: (nullable if name in OPTIONAL else kinds)[kind]
                      for name, kind in COLUMNS.items() if name in df.columns})


def _read_csv(path: Path, source: str) -> pd.DataFrame:
    import pandas as pd

    text = _complete_text(path)
    if not text.strip():
        return results_frame()
    # Everything is read as text and converted here: Python's float() reads
    # back exactly what repr() wrote, which pandas' fast parser need not.
    df = _later_columns(pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False),
                           _text)
    _check_columns(list(df.columns), source)
    convert = {float: float, int: int, bool: {"True": True, "False": False}.__getitem__}
    for name, kind in COLUMNS.items():
        if kind in convert:
            try:
                if name in OPTIONAL:
                    cells = df[name].map(lambda v, f=convert[kind]: None if v == "" else f(v))
                    df[name] = cells.astype(object)
                else:
                    df[name] = df[name].map(convert[kind]).astype(kind)
            except (KeyError, ValueError):
                bad = next(v for v in df[name] if not _parses(v, kind))
                raise SweepError("out", f"{source}: column {name} holds {bad!r}, expected "
                                 f"{kind.__name__} values") from None
    return with_column_types(df)


def _parses(text: str, kind: type) -> bool:
    if kind is bool:
        return text in ("True", "False")
    try:
        kind(text)
    except ValueError:
        return False
    return True


#: Columns added after results files were first written, and what an older
#: file's runs had: the parameter's default then (``method``; ``open_factor``
#: 1, the even partition, the only one there was), or NaN for a stage that was
#: not timed apart (``time_taut`` was in ``time_graph``, the others in none).
LATER_COLUMNS: dict[str, Any] = {
    "method": SCHEMA["method"].default,
    "open_factor": 1.0,
    **{f"time_{stage}": math.nan for stage in LATER_STAGES},
}


def _later_columns(df: pd.DataFrame, cell: Any) -> pd.DataFrame:
    """A table written before the :data:`LATER_COLUMNS` existed, with them added.

    ``cell`` turns each value into the file's kind of cell (text for CSV).
    """
    missing = [c for c in COLUMNS if c not in df.columns]
    if not missing or not set(missing) <= set(LATER_COLUMNS):
        return df  # nothing added later, or not a results table: _check_columns says so
    df = df.copy()
    for name in missing:
        df[name] = cell(LATER_COLUMNS[name])
    return df[[*COLUMNS, *(c for c in df.columns if c not in COLUMNS)]]


def _check_columns(found: list[str], source: str) -> None:
    if found != list(COLUMNS):
        missing = [c for c in COLUMNS if c not in found]
        extra = [c for c in found if c not in COLUMNS]
        detail = "; ".join(part for part in (
            f"missing {', '.join(missing)}" if missing else "",
            f"unexpected {', '.join(extra)}" if extra else "",
        ) if part) or "columns in another order"
        raise SweepError("out", f"{source} is not a pfik sweep results file of this version ({detail})")


def load_results(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Read a sweep's results (CSV or Parquet) into a :class:`pandas.DataFrame`.

    For Parquet, rows still in the journal of an interrupted sweep are included.
    Rows are in the order they finished.

    Raises
    ------
    SweepError
        When the file is not a pfik results table (wrong columns) or its name
        is neither ``.csv`` nor ``.parquet``/``.pq``.
    FileNotFoundError
        When there is no such file (nor journal).
    """
    import pandas as pd

    path = Path(path)
    fmt = results_format(path)
    if fmt == "csv":
        if not path.exists():
            raise FileNotFoundError(f"no results file {str(path)!r}")
        return _read_csv(path, str(path))
    parts = []
    if path.exists():
        df = _later_columns(pd.read_parquet(path), lambda v: v)
        _check_columns(list(df.columns), str(path))
        parts.append(with_column_types(df))
    journal = _journal(path)
    if journal.exists():
        parts.append(_read_csv(journal, str(journal)))
    if not parts:
        raise FileNotFoundError(f"no results file {str(path)!r}")
    return with_column_types(pd.concat(parts, ignore_index=True)) if len(parts) > 1 else parts[0]


class ResultWriter:
    """Appends one row per finished run to a CSV or Parquet results file.

    Parameters
    ----------
    path : str or Path
        ``.csv``, ``.parquet`` or ``.pq``.
    resume : bool
        Keep the rows already in the file (see :attr:`existing`) and append.
    overwrite : bool
        Start again even if the file exists. Without ``resume`` or
        ``overwrite``, an existing file is an error (finished runs are not
        thrown away by accident).

    Attributes
    ----------
    existing : pandas.DataFrame
        The rows that were in the file when it was opened (empty unless
        resuming).
    written : int
        Rows written since opening.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "rows.csv"
    >>> with ResultWriter(out) as writer:
    ...     writer.written
    0
    """

    def __init__(self, path: str | os.PathLike[str], *, resume: bool = False,
                 overwrite: bool = False) -> None:
        self.path = Path(path)
        self.format = results_format(self.path)
        if not self.path.parent.exists():
            raise SweepError("out", f"folder {str(self.path.parent)!r} does not exist")
        if self.format == "parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError:
                raise SweepError("out", "writing Parquet needs pyarrow (pip install pyarrow); "
                                 "or write a .csv file") from None
        self._csv_path = self.path if self.format == "csv" else _journal(self.path)
        there = self.path.exists() or self._csv_path.exists()
        if there and resume:
            self.existing = load_results(self.path)
            header = (_complete_text(self._csv_path).partition("\n")[0]
                      if self._csv_path.exists() else "")
            if header and header != ",".join(COLUMNS):
                raise SweepError("out", f"{str(self._csv_path)!r} was written by an older pfik "
                                 "(other columns); write the resumed runs to a new file")
        elif there and not overwrite:
            raise SweepError("out", f"{str(self.path)!r} already exists; resume it (--resume) or "
                             "start again (--overwrite)")
        else:
            for p in {self.path, self._csv_path}:
                p.unlink(missing_ok=True)
            self.existing = results_frame()
        self.written = 0
        new = not self._csv_path.exists() or not _complete_text(self._csv_path).strip()
        if not new:
            # Drop half a row left by a kill, so the next row starts on its own line.
            text = _complete_text(self._csv_path)
            with open(self._csv_path, "r+", encoding="utf-8", newline="") as fh:
                fh.truncate(len(text.encode("utf-8")))
        self._fh: io.TextIOWrapper | None = open(  # closed in close()
            self._csv_path, "w" if new else "a", encoding="utf-8", newline="")
        if new:
            self._line(list(COLUMNS))

    def _line(self, cells: list[str]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(cells)
        assert self._fh is not None
        # One write per row, flushed at once: a killed sweep keeps every finished run.
        self._fh.write(buf.getvalue())
        self._fh.flush()

    def write(self, row: Mapping[str, Any]) -> None:
        """Append one run's row (a dict with every column of :data:`COLUMNS`)."""
        if self._fh is None:
            raise ValueError("ResultWriter: the file is closed")
        missing = [c for c in COLUMNS if c not in row]
        if missing:
            raise ValueError(f"row: missing columns {', '.join(missing)}")
        self._line([_text(row[c]) for c in COLUMNS])
        self.written += 1

    def close(self) -> None:
        """Close the file; for Parquet, merge the journal into the Parquet file."""
        if self._fh is None:
            return
        self._fh.close()
        self._fh = None
        if self.format == "parquet":
            import pandas as pd

            parts = []
            if self.path.exists():
                parts.append(with_column_types(pd.read_parquet(self.path)))
            parts.append(_read_csv(self._csv_path, str(self._csv_path)))
            df = with_column_types(pd.concat(parts, ignore_index=True)) if len(parts) > 1 else parts[0]
            tmp = self.path.with_name(self.path.name + ".tmp")
            df.to_parquet(tmp, index=False)
            os.replace(tmp, self.path)  # atomic: the old file or the new one, never half
            self._csv_path.unlink()

    def __enter__(self) -> ResultWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
