"""Reads one of a run's CSV logs (exo-sim's ground truth, exo-controller's signal log).

Both are text: `#` comment lines, one header line of comma-separated column names, then one
comma-separated row per cycle (docs/simulator.md "Ground truth", docs/controller.md "Signal log").
Numbers become float64 (`nan` stays NaN); the columns named in `text_columns` are kept as strings.
Every error names the file, the line (1-based) and, for a bad cell, the character column
(1-based) and what was expected. numpy's C parser reads a regular file; when it refuses one, the
checked line-by-line reader finds the first bad line and names it.
"""

import dataclasses
import pathlib

import numpy as np


class RunFileError(Exception):
    """A run file that cannot be read: the message says FILE:LINE[:COLUMN]: what was expected."""


@dataclasses.dataclass
class RunTable:
    path: pathlib.Path
    comments: list          # the `#` lines' text, without '# '
    columns: list           # column names in file order
    numbers: np.ndarray     # rows x numeric columns, float64; text columns hold NaN
    text: dict              # text column name -> list of strings, one per row

    def has(self, name):
        return name in self._index

    def column(self, name):
        """The numeric column `name` (float64 array), or KeyError naming the file."""
        if name not in self._index:
            raise RunFileError(f"{self.path}: no column '{name}' (expected by exo-view)")
        return self.numbers[:, self._index[name]]

    def __post_init__(self):
        self._index = {n: i for i, n in enumerate(self.columns)}

    @property
    def rows(self):
        return self.numbers.shape[0]


def read_run_table(path, text_columns=()):
    path = pathlib.Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as e:
        raise RunFileError(f"{path}: cannot read: {e.strerror}") from None
    comments, header, header_line = [], None, 0
    first_row = len(lines)
    for i, line in enumerate(lines):
        if line.startswith("#"):
            comments.append(line[1:].strip())
            continue
        if not line.strip():
            continue
        header, header_line, first_row = line.strip().split(","), i + 1, i + 1
        break
    if header is None:
        raise RunFileError(f"{path}:{len(lines) + 1}: expected a header line of column names, "
                           "got the end of the file")
    if len(set(header)) != len(header):
        dup = next(n for n in header if header.count(n) > 1)
        raise RunFileError(f"{path}:{header_line}: column '{dup}' named twice")
    text_index = [header.index(n) for n in text_columns if n in header]
    fast = _read_fast(lines[first_row:], header, text_index)
    if fast is not None:
        return RunTable(path, comments, header, fast[0], fast[1])
    return _read_checked(path, lines, first_row, comments, header, text_index)


def _read_fast(body, header, text_index):
    """numpy's C parser over the rows; None on any irregularity (the checked reader then finds
    and names it). A 20-minute run (96 000 rows x 240 columns) in seconds, not half a minute."""
    rows = [line for line in body if line and not line.startswith("#")]
    if not rows:
        return None
    width = len(header)
    numeric = [c for c in range(width) if c not in text_index]
    try:
        values = np.loadtxt(rows, delimiter=",", usecols=numeric, dtype=np.float64, ndmin=2)
        text = {}
        if text_index:
            cells = np.loadtxt(rows, delimiter=",", usecols=text_index, dtype=str, ndmin=2,
                               comments=None)
            text = {header[c]: list(cells[:, k]) for k, c in enumerate(text_index)}
    except ValueError:
        return None
    if values.shape != (len(rows), len(numeric)) or any(r.count(",") != width - 1 for r in rows):
        return None
    matrix = np.full((len(rows), width), np.nan)
    matrix[:, numeric] = values
    return matrix, text


def _read_checked(path, lines, first_row, comments, header, text_index):
    width = len(header)
    numbers, text = [], {header[c]: [] for c in text_index}
    for i in range(first_row, len(lines)):
        line = lines[i]
        if not line or line.startswith("#"):
            continue
        cells = line.split(",")
        if len(cells) != width:
            # A run stopped while writing leaves a short last line: say so, never guess.
            raise RunFileError(f"{path}:{i + 1}: expected {width} comma-separated values "
                               f"(the header's columns), got {len(cells)}")
        raw = list(cells)
        for c in text_index:
            text[header[c]].append(cells[c])
            cells[c] = "nan"
        try:
            numbers.append([float(v) for v in cells])
        except ValueError:
            for c, v in enumerate(cells):
                try:
                    float(v)
                except ValueError:
                    char = sum(len(x) + 1 for x in raw[:c]) + 1  # 1-based character column
                    raise RunFileError(
                        f"{path}:{i + 1}:{char}: column '{header[c]}': expected a number, "
                        f"got '{v}'") from None
    matrix = np.array(numbers, dtype=np.float64).reshape(len(numbers), width)
    return RunTable(path, comments, header, matrix, text)
