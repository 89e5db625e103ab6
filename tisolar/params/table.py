"""Parameter tables: one DataFrame row per instance ⇄ :class:`InstanceParams`."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .fields import ParamError
from .instance import DERIVED_ALIASES, InstanceParams, resolve_path
from .presets import preset

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["instances_from_table", "table_from_instances", "read_parameter_table", "MODEL_COLUMN", "REPLICATE_COLUMN", "NON_PARAMETER_COLUMNS"]

MODEL_COLUMN = "model"
"""Optional column naming a preset per row; other columns override it."""

REPLICATE_COLUMN = "replicate_of"
"""Optional column: the row a noise-floor replicate repeats with its inputs moved far below
any tolerance (:func:`tisolar.study.sensitivity.add_noise_replicates`), −1 for the design's own rows.
Not a parameter; the summary keeps it, and the reductions leave replicates out of every
statistic but the noise floor."""

DESIGN_COLUMNS = ("_block", "_row")
"""A Saltelli design's bookkeeping (:class:`tisolar.study.sensitivity.SaltelliDesign`): which matrix
and row a run comes from. Not parameters: ``EnsembleStudy(params=design.table)`` runs it as it
is, and the summary keeps them."""

NON_PARAMETER_COLUMNS = (MODEL_COLUMN, REPLICATE_COLUMN) + DESIGN_COLUMNS


def _value(v):
    # numpy scalars → Python scalars so the dataclass validation sees plain types
    if isinstance(v, (list, tuple, dict, set)) or (hasattr(v, "ndim") and getattr(v, "ndim", 0) > 0):
        raise ParamError(f"{v!r} is invalid: one value per cell is required, not a {type(v).__name__}")
    return v.item() if hasattr(v, "item") else v


def instances_from_table(table: "pd.DataFrame", *, base: InstanceParams | str | None = None
                         ) -> list[InstanceParams]:
    """Turn each row into an :class:`InstanceParams`.

    Args:
        table: columns are parameter keys (dotted ``section.field`` or aliases) and an
            optional ``model`` column naming a preset per row.
        base: preset name or params that rows without a ``model`` start from.

    Raises:
        ParamError: naming the row, the column and the problem.
    """
    import pandas as pd
    if base is None:
        base = InstanceParams()
    elif isinstance(base, str):
        base = preset(base)
    if not isinstance(table, pd.DataFrame):
        raise ParamError(f"table: a pandas DataFrame is required, got {type(table).__name__}")
    dup = sorted({str(c) for c in table.columns[table.columns.duplicated()]})
    if dup:
        raise ParamError(f"columns {dup} appear more than once; each parameter needs one column")
    cols = [c for c in table.columns if c not in NON_PARAMETER_COLUMNS]
    for c in cols:
        if not isinstance(c, str):
            raise ParamError(f"column {c!r}: a parameter name (a string) is required")
        if c in DERIVED_ALIASES:
            continue
        try:
            resolve_path(c)
        except ParamError as e:
            raise ParamError(f"column {c!r}: {e}") from None
    out = []
    for row_no, (idx, row) in enumerate(table.iterrows()):
        try:
            start = base
            if MODEL_COLUMN in table.columns and isinstance(row[MODEL_COLUMN], str):
                start = preset(row[MODEL_COLUMN])
            ov = {}
            for c in cols:
                if isinstance(row[c], float) and pd.isna(row[c]):
                    continue
                try:
                    ov[c] = _value(row[c])
                except ParamError as e:
                    raise ParamError(f"column {c!r}: {e}") from None
            out.append(start.replace(ov))
        except ParamError as e:
            raise ParamError(f"row {row_no} (index {idx!r}): {e}") from None
    return out


def read_parameter_table(path) -> "pd.DataFrame":
    """A parameter table from a CSV or Parquet file; ValueError saying why not."""
    from pathlib import Path

    import pandas as pd
    f = Path(path)
    if not f.is_file():
        raise ValueError(f"no such file ({f})")
    if f.suffix.lower() not in (".csv", ".parquet", ".pq"):
        raise ValueError("a .csv or .parquet file is required")
    try:
        t = pd.read_csv(f) if f.suffix.lower() == ".csv" else pd.read_parquet(f)
    except Exception as e:          # noqa: BLE001 - whatever the reader raises, say which file
        raise ValueError(f"cannot read it ({type(e).__name__}: {e})") from None
    if len(t) == 0:
        raise ValueError("it has no rows")
    return t


def table_from_instances(instances: list[InstanceParams]) -> "pd.DataFrame":
    """All parameters of each instance as one row with dotted column names."""
    import pandas as pd
    return pd.DataFrame([p.flat() for p in instances])
