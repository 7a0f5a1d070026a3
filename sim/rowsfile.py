"""An episode's rows streamed to ``rows.parquet`` as it runs, in row groups, so memory stays flat whatever the
duration; read back in batches (metrics, plots) or whole into pandas (``pandas.read_parquet``).

Columns (one per scalar, SI units): ``t`` [s]; ``com_x``, ``com_y``, ``com_z`` [m]; ``com_velocity_x``, ``_y``
[m/s]; ``com_planned_x``, ``_y``, ``zmp_measured_x``, ``_y``, ``zmp_planned_x``, ``_y``, ``zmp_estimated_x``, ``_y``,
``base_error_x``, ``_y`` [m]; ``wrench_fx`` ... ``wrench_nz`` [N, N m] (applied at the CoM); ``left_x``, ``left_y``
[m], ``left_yaw`` [rad], ``left_z`` [m], ``left_contact`` (bool), the same for ``right``; ``com_reference_x``,
``_y`` [m], ``wrench_reference_fx`` ... ``_nz`` and ``hand_wrench_fx`` ... ``_nz`` [N, N m], ``interaction_x``,
``_y``, ``_z`` [N], ``object_tilt`` [deg] and ``object_gap`` [m] (NaN where they do not apply). The per-row body
transforms of the recording (``Rows.extra``) and the IK step durations are not in the file.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .plant import SIDES, Rows

GROUP_ROWS = 20_000  # rows per row group (written when that many accumulate) and per batch read back
WRENCH = ("fx", "fy", "fz", "nx", "ny", "nz")
VECTORS = {  # Rows attribute: column suffixes
    "com": ("x", "y", "z"),
    "com_velocity": ("x", "y"),
    "com_planned": ("x", "y"),
    "zmp_measured": ("x", "y"),
    "zmp_planned": ("x", "y"),
    "zmp_estimated": ("x", "y"),
    "base_error": ("x", "y"),
    "wrench": WRENCH,
    "com_reference": ("x", "y"),
    "wrench_reference": WRENCH,
    "hand_wrench": WRENCH,
    "interaction": ("x", "y", "z"),
}
SCALARS = ("object_tilt", "object_gap")  # Rows attributes of shape (n,)


def columns(rows: Rows) -> dict[str, np.ndarray]:
    """The file's columns of ``rows`` (name: (n,) array)."""
    out = {"t": rows.t}
    for attr, suffixes in VECTORS.items():
        values = getattr(rows, attr)
        out.update({f"{attr}_{s}": values[:, i] for i, s in enumerate(suffixes)})
    out.update({attr: getattr(rows, attr) for attr in SCALARS})
    for j, side in enumerate(SIDES):
        out.update(
            {f"{side}_x": rows.feet[:, j, 0], f"{side}_y": rows.feet[:, j, 1], f"{side}_yaw": rows.feet[:, j, 2]}
        )
        out.update({f"{side}_z": rows.feet_z[:, j], f"{side}_contact": rows.contact[:, j]})
    return out


def from_columns(table: dict[str, np.ndarray]) -> Rows:
    """Rows from the file's columns (``extra`` and ``ik_ms`` empty)."""

    def stack(names: list[str]) -> np.ndarray:
        return np.stack([np.asarray(table[n], dtype=float) for n in names], axis=1)

    values = {attr: stack([f"{attr}_{s}" for s in suffixes]) for attr, suffixes in VECTORS.items()}
    values.update({attr: np.asarray(table[attr], dtype=float) for attr in SCALARS})
    feet = np.stack([stack([f"{side}_x", f"{side}_y", f"{side}_yaw"]) for side in SIDES], axis=1)
    return Rows(
        t=np.asarray(table["t"], dtype=float),
        feet=feet,
        feet_z=stack([f"{side}_z" for side in SIDES]),
        contact=np.stack([np.asarray(table[f"{side}_contact"], dtype=bool) for side in SIDES], axis=1),
        **values,
    )


class RowsWriter:
    """Appends an episode's rows to a parquet file, in row groups of ``group_rows`` rows.

    The rows of each period are copied into one fixed buffer of ``group_rows`` rows per file column (~8 MB at
    GROUP_ROWS; the recording's per-row body transforms are not kept), written out as a row group when it is full:
    the memory is the same whatever the duration.

    Args:
        path: the file (``rows.parquet``), replaced if it exists.
        group_rows: rows per row group (the last one may hold fewer).
    """

    def __init__(self, path: Path, group_rows: int = GROUP_ROWS) -> None:
        self.path = Path(path)
        self.group_rows = int(group_rows)
        self.rows = 0  # written so far, buffered included
        self._buffer: dict[str, np.ndarray] | None = None  # file column: (group_rows,) values
        self._filled = 0  # rows in the buffer
        self._writer: pq.ParquetWriter | None = None

    def write(self, rows: Rows) -> None:
        """Buffer the rows of one period; a row group goes to the file each time ``group_rows`` accumulate."""
        values = columns(rows)
        if self._buffer is None:
            self._buffer = {name: np.empty(self.group_rows, dtype=v.dtype) for name, v in values.items()}
        n, done = len(rows), 0
        while done < n:
            k = min(n - done, self.group_rows - self._filled)
            for name, column in values.items():
                self._buffer[name][self._filled : self._filled + k] = column[done : done + k]
            self._filled += k
            self.rows += k
            done += k
            if self._filled == self.group_rows:
                self.flush()

    def flush(self) -> None:
        """Write what is buffered as a row group."""
        if not self._filled:
            return
        table = pa.table({name: column[: self._filled] for name, column in self._buffer.items()})
        if self._writer is None:
            self._writer = pq.ParquetWriter(self.path, table.schema)
        try:  # a KeyboardInterrupt (a signal) right after the write must not leave the rows buffered to write again
            self._writer.write_table(table)
        finally:
            self._filled = 0

    def close(self) -> None:
        """Flush and close the file (a file with the schema and no rows when nothing was written)."""
        self.flush()
        if self._writer is None:
            self._writer = pq.ParquetWriter(self.path, pa.table(columns(Rows.empty())).schema)
        self._writer.close()


def read_batches(path: Path, batch_rows: int = GROUP_ROWS) -> Iterator[Rows]:
    """The file's rows in order, at most ``batch_rows`` at a time, one row group read at a time (memory: one row
    group, whatever the file's length; ``ParquetFile.iter_batches`` kept ~5 MB more per row group read)."""
    with pq.ParquetFile(path) as f:
        for g in range(f.num_row_groups):
            group = f.read_row_group(g, use_threads=False)
            table = {name: group.column(name).to_numpy() for name in group.column_names}
            del group
            for start in range(0, len(table["t"]), batch_rows):
                yield from_columns({name: column[start : start + batch_rows] for name, column in table.items()})


def count_rows(path: Path) -> int:
    """Rows in the file (from its metadata)."""
    with pq.ParquetFile(path) as f:
        return f.metadata.num_rows


def read_rows(path: Path, every: int = 1) -> Rows:
    """All the file's rows, or one in ``every`` (the first of each batch of ``every`` rows kept)."""
    parts, offset = [], 0
    for batch in read_batches(path):
        keep = np.flatnonzero((np.arange(len(batch)) + offset) % every == 0)
        offset += len(batch)
        parts.append(batch.take(keep))
    return Rows.concatenate(parts)
