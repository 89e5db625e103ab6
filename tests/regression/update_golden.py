"""Regenerate the golden regression tables, their tolerances, and print what moved.

Run only when a change of results is intended, and say why in ``cases.REFERENCE``:

    python tests/regression/update_golden.py            # results, series and tolerances
    python tests/regression/update_golden.py --dry-run  # only print what moved
"""
import argparse
import subprocess
import sys
from pathlib import Path

import pandas as pd

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from cases import (PERTURBATIONS, REFERENCE, TOLERANCE_FACTOR, TOLERANCE_FLOOR, platform_key,  # noqa: E402
                   run_cases)
from golden import moved, tolerances  # noqa: E402

from tisolar.io.files import write_parquet  # noqa: E402

TABLES = {"results": "golden_results.parquet", "series": "golden_series.parquet"}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dry-run", action="store_true", help="print what moved; write nothing")
    args = ap.parse_args(argv)
    now = dict(zip(TABLES, run_cases()))
    for which, name in TABLES.items():
        path = HERE / name
        if path.exists():
            lines = moved(now[which], pd.read_parquet(path))
            print(f"{which}: " + ("unchanged bit for bit" if not lines else "moved:"))
            print("\n".join(lines)) if lines else None
    if args.dry_run:
        return
    perturbed = {label: dict(zip(TABLES, run_cases(p))) for label, p in PERTURBATIONS.items()}
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=HERE).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain", "tisolar"], capture_output=True, text=True,
                                cwd=HERE.parents[1]).stdout.strip())
    meta = dict(REFERENCE, produced_at_commit=commit + ("+changes" if dirty else ""), platform=platform_key(),
                tolerance=f"{TOLERANCE_FACTOR:g} × the largest change of {', '.join(PERTURBATIONS)}, "
                          f"at least {TOLERANCE_FLOOR:g} of the case's scale")
    for which, name in TABLES.items():
        write_parquet(now[which], HERE / name, meta)
        tol = tolerances(now[which], [perturbed[k][which] for k in PERTURBATIONS], TOLERANCE_FACTOR, TOLERANCE_FLOOR)
        write_parquet(tol, HERE / f"golden_tolerance_{which}.parquet", meta)
    print(f"wrote {len(now['results'])} cases, {len(now['series'])} series rows and their tolerances "
          f"(commit {meta['produced_at_commit']}, platform {meta['platform']})")


if __name__ == "__main__":
    main()
