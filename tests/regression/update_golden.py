"""Regenerate the golden regression table (summary and time-series samples of every case).

Run only when a change of results is intended, and say why in ``cases.REFERENCE``:

    python tests/regression/update_golden.py
"""
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from cases import REFERENCE, run_cases  # noqa: E402

from tisolar.files import write_parquet  # noqa: E402


def main() -> None:
    summary, ts = run_cases()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=HERE).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain", "tisolar"], capture_output=True, text=True,
                                cwd=HERE.parents[1]).stdout.strip())
    meta = dict(REFERENCE, produced_at_commit=commit + ("+changes" if dirty else ""))
    write_parquet(summary, HERE / "golden_summary.parquet", meta)
    write_parquet(ts, HERE / "golden_timeseries.parquet", meta)
    print(f"wrote {len(summary)} cases, {len(ts)} time-series rows (commit {meta['produced_at_commit']})")


if __name__ == "__main__":
    main()
