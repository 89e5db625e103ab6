"""Rebuild docs/img from the shipped runs and studies, and say where every figure came from.

Every figure the docs show is listed here with the command that makes it and the file of its
output folder it is copied from. The script copies each one into docs/img and writes
``docs/img/PROVENANCE.md``: figure, command, source, the code commit the source was made on
(from its Parquet or JSON metadata) and the source's date. A source that is missing is run
first with ``--run`` (each command's own wall time is in the doc that shows the figure), or
listed as missing; for a figure whose source came from an earlier commit, the engine files
(tisolar/) and the study file that changed since are listed, so a stale figure shows as stale
and a reader can judge whether the change touches it.

Command:
    python studies/docs_figures.py [--out-root out] [--run] [--only NAME ...]
"""
from __future__ import annotations

import argparse
import datetime
import json
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMG = ROOT / "docs" / "img"

# source folder (under --out-root) → (the command that fills it, {docs/img path: file in the folder})
SOURCES = {
    "cjm": ("tisolar run --model CJ-M --t-end 40 --out {out}", {"clearance_cjm.png": "clearance.png"}),
    "cjt": ("tisolar run --model CJ-T --t-end 120 --out {out}", {"clearance_cjt.png": "clearance.png"}),
    "ijt": ("tisolar run --model IJ-T --t-end 120 --out {out}", {"thermal_ijt.png": "temperature.png"}),
    "connection": ("python studies/paper/connection_type.py --out {out} --t-end 120",
                   {"connection_type.png": "connection_type.png"}),
    "validation": ("tisolar validate --out {out}",
                   {"free_floating.png": "free_floating.png", "cantilever_large_load.png": "cantilever_large_load.png",
                    "thermal_transient.png": "thermal_transient.png"}),
    "peer": ("python studies/validation/exudyn_peer.py --out {out}",
             {"peer_case_A.png": "peer_case_A.png", "peer_case_B.png": "peer_case_B.png",
              "peer_case_C.png": "peer_case_C.png",
              "peer_case_C_statistics.png": "peer_case_C_statistics.png"}),
    "energy_balance": ("python studies/validation/energy_balance.py --out {out}",
                       {"energy_order.png": "energy_order.png"}),
    "paper": ("tisolar paper --out {out}", {f"paper/fig{n:02d}.png": f"fig{n:02d}.png" for n in range(4, 21)}),
    "claims_robustness": ("python studies/paper/claims_robustness.py --out {out}",
                          {"paper/claim_ratios.png": "claim_ratios.png"}),
    "wear": ("tisolar ensemble studies/wear_vs_clearance.toml --out {out}",
             {"studies/wear_map.png": "wear_map.png", "studies/wear_vs_x.png": "wear_vs_x.png"}),
    "mc": ("tisolar ensemble studies/monte_carlo_clearance.toml --n 256 --out {out}",
           {"studies/mc_convergence.png": "mc_convergence.png", "studies/mc_distributions.png": "mc_distributions.png"}),
    "sensitivity": ("tisolar ensemble studies/sensitivity_clearance.toml --out {out}",
                    {"studies/sobol_max_wear_depth.png": "sobol_max_wear_depth.png",
                     "studies/sobol_max_abs_contact_force.png": "sobol_max_abs_contact_force.png",
                     "studies/sobol_max_abs_late_body_theta.png": "sobol_max_abs_late_body_theta.png",
                     "studies/scatter_max_wear_depth.png": "scatter_max_wear_depth.png"}),
    "first_order": ("tisolar ensemble studies/sensitivity_clearance_first_order.toml --out {out}",
                    {"studies/first_order_max_wear_depth.png": "first_order_max_wear_depth.png",
                     "studies/first_order_max_abs_late_body_theta.png": "first_order_max_abs_late_body_theta.png"}),
    "stability": ("tisolar ensemble studies/stability_map.toml --out {out}",
                  {"studies/stability_map.png": "stability_map.png",
                   "studies/settling_time_map.png": "settling_time_map.png"}),
    "wear_life": ("tisolar life studies/wear_life.toml --out {out}",
                  {"wear_life_depth.png": "life_depth.png", "wear_life_map.png": "life_map_wear.png",
                   "wear_life_profiles.png": "life_profiles.png"}),
}


def source_commit(folder: Path) -> tuple[str, str]:
    """(commit, date) the folder's results were made on, from their metadata."""
    from tisolar.io.files import read_parquet_metadata
    for name in ("summary.parquet", "life/life_summary.parquet", "life_summary.parquet"):
        f = folder / name
        if f.is_file():
            meta = read_parquet_metadata(f)
            prov = meta.get("provenance", meta)
            return str(prov.get("git_commit", "?"))[:12], str(prov.get("created", "?"))
    for name in ("provenance.json", "peer.json", "validation.json"):
        f = folder / name
        if f.is_file():
            data = json.loads(f.read_text())
            data = data.get("provenance", data) if isinstance(data, dict) else data
            if isinstance(data, dict) and "git_commit" in data:
                return str(data["git_commit"])[:12], str(data.get("created", "?"))
    when = datetime.datetime.fromtimestamp(folder.stat().st_mtime, datetime.timezone.utc).isoformat(timespec="seconds")
    return "? (no metadata)", when


def tree_commit() -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "tisolar"], capture_output=True, text=True,
                           cwd=ROOT).stdout.strip()
    return out + ("+changes" if dirty else "")


def _commit_of(cell: str) -> str:
    """The commit hash at the start of a provenance cell ("abc1234+changes (...)" → "abc1234")."""
    return cell.split()[0].split("+")[0] if cell.strip() else ""


def changed_since(commit: str, head: str, command: str = "") -> list[str] | None:
    """The engine files (tisolar/ less the validation ladder's records, whose text and
    tolerances do not move a simulation) and the study file the command names that differ
    between ``commit`` and ``head``; [] when none (the figure is current), None when the commit
    is unknown."""
    if not commit or commit.startswith("?"):
        return None
    study_files = [w for w in command.split() if w.endswith(".toml")]
    diff = subprocess.run(["git", "diff", "--name-only", commit, _commit_of(head), "--", "tisolar",
                           ":!tisolar/validation", *study_files], capture_output=True, text=True, cwd=ROOT)
    if diff.returncode != 0:
        return None
    return [line.removeprefix("tisolar/") for line in diff.stdout.split()]


def staleness(commit: str, head: str, command: str) -> str:
    """'' for a current figure, else what changed since it was made."""
    changed = changed_since(_commit_of(commit), head, command)
    if changed is None:
        return " (commit unknown: re-run)"
    return f" (changed since: {', '.join(changed)})" if changed else ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out-root", default="out")
    ap.add_argument("--run", action="store_true", help="run the command of every missing source first")
    ap.add_argument("--only", nargs="*", help="source names (keys of SOURCES)")
    args = ap.parse_args(argv)
    root = Path(args.out_root)
    names = args.only or list(SOURCES)
    unknown = [n for n in names if n not in SOURCES]
    if unknown:
        ap.error(f"unknown sources {unknown}: known {list(SOURCES)}")
    rows, missing = [], []
    for name in names:
        cmd, files = SOURCES[name]
        folder = root / name
        command = cmd.format(out=folder)
        if args.run and not all((folder / f).is_file() for f in files.values()):
            argv_ = shlex.split(command)
            if argv_[0] == "tisolar":
                argv_ = [sys.executable, "-m", "tisolar.cli"] + argv_[1:]
            elif argv_[0] == "python":
                argv_ = [sys.executable] + argv_[1:]
            print(f"running {command}", flush=True)
            subprocess.run(argv_, cwd=ROOT, check=True)
        commit, when = source_commit(folder) if folder.exists() else ("", "")
        for target, src in files.items():
            f = folder / src
            if not f.is_file():
                missing.append(f"{target} ({command})")
                if (IMG / target).is_file():     # the shipped copy stays; say which commit last wrote it
                    last = subprocess.run(["git", "log", "-1", "--format=%h %cs", "--", f"docs/img/{target}"],
                                          capture_output=True, text=True, cwd=ROOT).stdout.split()
                    if last:
                        rows.append((target, command, "", f"{last[0]} (docs/img, not rebuilt)", last[1]))
                continue
            (IMG / target).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f, IMG / target)
            rows.append((target, command, f"{folder}/{src}", commit, when))
    head = tree_commit()
    keep = {}
    prov = IMG / "PROVENANCE.md"
    if prov.is_file():              # figures not rebuilt this time keep their line, staleness re-judged
        for line in prov.read_text().splitlines():
            if not line.startswith("| `"):
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) == 4 and (IMG / cells[0].strip("`")).is_file():
                target, command = cells[0].strip("`"), cells[1].strip("`")
                commit = cells[2].split(" ")[0]
                stale = staleness(commit, head, command)
                keep[target] = f"| `{target}` | `{command}` | {commit}{stale} | {cells[3]} |"
    for target, command, src, commit, when in rows:
        stale = staleness(commit, head, command)
        keep[target] = f"| `{target}` | `{command}` | {commit}{stale} | {when} |"
    lines = ["# Where the figures in docs/img come from", "",
             f"Written by `python studies/docs_figures.py` (tree at {head}). Each figure is a copy of a file of "
             "its command's output folder; the commit is the one recorded in that folder's metadata.", "",
             "| figure | command | commit | made |", "|---|---|---|---|"]
    lines += [keep[k] for k in sorted(keep)]
    prov.write_text("\n".join(lines) + "\n")
    print(f"copied {len(rows)} figures; {prov}")
    for m in missing:
        print(f"  missing: {m}")
    return 0 if not missing else 1


if __name__ == "__main__":
    sys.exit(main())
