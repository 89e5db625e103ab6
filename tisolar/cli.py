"""Command line: ``tisolar run | validate | ensemble | paper | presets | params``."""
from __future__ import annotations

import argparse
import ast
import math
import sys
from pathlib import Path

__all__ = ["main", "parse_value"]


def parse_value(text: str):
    """``--set`` values: true/false, numbers, arithmetic with ``pi`` (``0.75*pi``), or strings."""
    low = text.strip().lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    if low in ("none", "null"):
        return None
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        pass
    try:
        tree = ast.parse(text, mode="eval")
        allowed = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Load,
                   ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)
        if all(isinstance(n, allowed) for n in ast.walk(tree)) and \
                all(n.id in ("pi", "deg") for n in ast.walk(tree) if isinstance(n, ast.Name)):
            return float(eval(compile(tree, "<set>", "eval"), {"__builtins__": {}},
                              {"pi": math.pi, "deg": math.pi / 180}))
    except SyntaxError:
        pass
    return text


def _overrides(pairs):
    out = {}
    for item in pairs or []:
        if "=" not in item:
            raise SystemExit(f"--set expects section.field=value, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = parse_value(v)
    return out


def _cmd_run(args) -> int:
    from .params import ParamError, preset
    from .runner import simulate
    try:
        p = preset(args.model, _overrides(args.set))
    except ParamError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    res = simulate(p, t_end=args.t_end, output_dt=args.output_dt, arch=args.arch,
                   progress=not args.quiet, names=[args.model])
    files = res.save(args.out)
    s = res.summary.iloc[0]
    print(f"{args.model}: {s['status']} at t = {args.t_end} s; {int(s['steps'])} steps, "
          f"{s['newton_per_step']:.2f} Newton iterations/step; wall {res.wall_time:.1f} s "
          f"(+{res.compile_time:.1f} s compile)")
    print(f"  max |body θ| = {s['max_abs_body_theta']:.3e} rad, max |latch torque| = "
          f"{s['max_abs_latch_torque']:.3e} N·m, max |tip deflection| = {s['max_abs_tip_y_rel']:.3e} m")
    if p.thermal.load == "fem":
        print(f"  max ΔT (root element) = {s['max_abs_dT_root']:.3f} K, final ΔT = {s['final_dT_root']:.3f} K, "
              f"final upper face {s['final_T_up_root']:.2f} K")
    if p.joint.kind == "clearance":
        print(f"  max contact force = {s['max_abs_contact_force']:.4g} N, impacts = {int(s['impacts'])}, "
              f"slip = {s['slip_distance']:.4g} m, max wear depth = {s['max_wear_depth']:.4g} m "
              f"at {s['wear_peak_angle_deg']:.1f}°; rejected steps {int(s['rejected_steps'])}")
    for k, f in files.items():
        print(f"  wrote {f}")
    return 0 if s["status"] == "finished" else 1


def _cmd_validate(args) -> int:
    from .validation.ladder import run_ladder
    only = args.only.split(",") if args.only else None
    records = run_ladder(Path(args.out), only=only, progress=not args.quiet)
    failed = [r for r in records if not r.passed]
    print(f"{len(records) - len(failed)}/{len(records)} validation records passed; "
          f"report in {Path(args.out) / 'report.md'}")
    for r in failed:
        print(f"  FAILED {r.name}: value {r.value:.6g} vs reference {r.reference:.6g} "
              f"(rel. error {r.rel_error:.3g} > tolerance {r.tolerance:.3g})")
    return 0 if not failed else 1


def _cmd_ensemble(args) -> int:
    from .ensemble import run_ensemble
    from .studyfile import StudyFileError, load_study
    try:
        spec = load_study(args.study, quick=args.quick)
    except StudyFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        dask_opts = {}
        if args.scheduler == "dask":
            dask_opts = dict(address=args.address, cpu_threads=args.worker_threads)
            if args.address is None:
                dask_opts["n_workers"] = args.workers
        elif args.address or args.workers or args.worker_threads:
            print("error: --address/--workers/--worker-threads need --scheduler dask", file=sys.stderr)
            return 2
        res = run_ensemble(spec.study, arch=args.arch, out_dir=out, resume=args.resume,
                           progress=not args.quiet, scheduler=args.scheduler, **dask_opts)
    except ImportError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (FileExistsError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    files = write_study_reductions(spec, res, out)
    s = res.summary
    print(f"{spec.study.name}: {len(s)} instances, {int((s['status'] == 'finished').sum())} finished, "
          f"{int((s['status'] == 'failed').sum())} failed; wall {res.wall_time:.1f} s")
    ran = res.shards[~res.shards["from_checkpoint"]] if len(res.shards) else res.shards
    if len(ran):
        print(f"  {len(ran)} shards run on {ran['worker'].nunique()} process(es): wall per shard "
              f"{ran['wall_s'].mean():.2f} s (min {ran['wall_s'].min():.2f}, max {ran['wall_s'].max():.2f}), "
              f"of which set-up/compile {ran['setup_s'].mean():.2f} s; {ran['wall_s'].sum() / ran['instances'].sum():.4f} "
              f"s per instance; table: {out / 'shards.csv'}")
    for f in files:
        print(f"  wrote {f}")
    return 0


def write_study_reductions(spec, res, out: Path) -> list[Path]:
    """Maps, Monte Carlo tables and their plots for a finished study."""
    from .plotting import plot_distributions, plot_heatmap, plot_scatter_bands
    from .results import write_parquet
    from .tables import group_stats, mc_statistics, stability_map, wear_map
    files = [out / "summary.parquet"]
    s = res.summary
    if "wear" in spec.maps:
        m = spec.maps["wear"]
        value = m.get("value", "max_wear_depth")
        wm = wear_map(s, m["x"], m.get("y"), value)
        files.append(write_parquet(wm, out / "wear_map.parquet", res.metadata))
        wm.to_csv(out / "wear_map.csv", index=False)
        if m.get("y"):
            files.append(plot_heatmap(wm, m["x"], m["y"], "mean", out / "wear_map.png",
                                      label=f"mean {value} [m]", title="wear map"))
        files.append(plot_scatter_bands(s, m["x"], value, out / "wear_vs_x.png", label=f"{value} [m]"))
    if "stability" in spec.maps:
        m = spec.maps["stability"]
        sm = stability_map(s, m["x"], m["y"])
        files.append(write_parquet(sm, out / "stability_map.parquet", res.metadata))
        sm.to_csv(out / "stability_map.csv", index=False)
        files.append(plot_heatmap(sm, m["x"], m["y"], "fraction", out / "stability_map.png",
                                  label="fraction settled [-]",
                                  title=f"|θ| ≤ {spec.study.attitude_threshold:g} rad after settling"))
        # the settling time itself, continuous, beside the yes/no fraction
        st = group_stats(s, [m["x"], m["y"]], "settling_time")
        st.to_csv(out / "settling_time_map.csv", index=False)
        files.append(out / "settling_time_map.csv")
        files.append(plot_heatmap(st, m["x"], m["y"], "mean", out / "settling_time_map.png",
                                  label="mean settling time [s]",
                                  title=f"time after which |θ| stays ≤ {spec.study.attitude_threshold:g} rad"))
    if spec.mc:
        cols = spec.mc.get("columns", ["max_wear_depth"])
        st = mc_statistics(s, cols, spec.mc.get("exceed"))
        st.to_csv(out / "mc_statistics.csv", index=False)
        files.append(out / "mc_statistics.csv")
        files.append(plot_distributions(s, cols, out / "mc_distributions.png"))
    return files


def _cmd_paper(args) -> int:
    from .paper import FIGURES, run_paper
    figs = [int(f) for f in args.figures.split(",")] if args.figures else None
    if figs and not set(figs) <= set(FIGURES):
        print(f"error: --figures: the paper's figures are {FIGURES[0]}–{FIGURES[-1]}", file=sys.stderr)
        return 2
    res, claims, files = run_paper(args.out, t_end=args.t_end, figures=figs, progress=not args.quiet,
                                   arch=args.arch)
    print(f"{len(claims)} claims, {int((claims['verdict'] == 'agrees').sum())} agree; wall "
          f"{res.wall_time + res.compile_time:.1f} s")
    for f in files:
        print(f"  wrote {f}")
    return 0


def _cmd_presets(args) -> int:
    from .params import PRESETS
    for name, ov in PRESETS.items():
        print(f"{name:8s} " + ", ".join(f"{k}={v!r}" for k, v in ov.items()))
    return 0


def _cmd_params(args) -> int:
    import dataclasses
    from .params.sections import SECTION_TYPES
    for sec, cls in SECTION_TYPES.items():
        for f in dataclasses.fields(cls):
            m = f.metadata
            print(f"{sec}.{f.name:22s} {f.default!r:>22}  [{m['unit']}]  {m['doc']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="tisolar", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="simulate one model and write Parquet tables and a plot")
    r.add_argument("--model", default="III", help="preset name (see `tisolar presets`)")
    r.add_argument("--t-end", type=float, default=20.0, help="end time [s]")
    r.add_argument("--output-dt", type=float, default=0.05, help="output interval [s]")
    r.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE",
                   help="override a parameter (repeatable), e.g. spring.preload_angle=0.5*pi")
    r.add_argument("--out", default="out/run", help="output directory")
    r.add_argument("--arch", default="cpu", help="Taichi arch: cpu, cuda, vulkan")
    r.add_argument("--quiet", action="store_true", help="no progress line")
    r.set_defaults(func=_cmd_run)
    v = sub.add_parser("validate", help="run the validation ladder and write a report")
    v.add_argument("--out", default="out/validation")
    v.add_argument("--only", help="comma-separated record names or prefixes")
    v.add_argument("--quiet", action="store_true")
    v.set_defaults(func=_cmd_validate)
    e = sub.add_parser("ensemble", help="run a study file (TOML): tables, maps, plots")
    e.add_argument("study", help="study file, e.g. studies/wear_vs_clearance.toml")
    e.add_argument("--out", default="out/study", help="output directory (also holds the checkpoints)")
    e.add_argument("--resume", action="store_true", help="continue an interrupted study from its checkpoints")
    e.add_argument("--quick", action="store_true", help="the study's small [quick] variant")
    e.add_argument("--arch", default=None, help="Taichi arch (default: the study's arch, else cpu)")
    e.add_argument("--scheduler", choices=("local", "dask"), default="local",
                   help="local: shards one after another here; dask: shards as Dask tasks")
    e.add_argument("--address", help="Dask scheduler, tcp://HOST:PORT (default: start a LocalCluster)")
    e.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    e.add_argument("--worker-threads", type=int, help="Taichi CPU threads per Dask worker")
    e.add_argument("--quiet", action="store_true")
    e.set_defaults(func=_cmd_ensemble)
    pp = sub.add_parser("paper", help="all nine models as one batch: the paper's Figs 4–20 and claims")
    pp.add_argument("--out", default="out/paper")
    pp.add_argument("--t-end", type=float, default=120.0)
    pp.add_argument("--figures", help="comma-separated figure numbers (default: 4–20)")
    pp.add_argument("--arch", default="cpu")
    pp.add_argument("--quiet", action="store_true")
    pp.set_defaults(func=_cmd_paper)
    sub.add_parser("presets", help="list the models").set_defaults(func=_cmd_presets)
    sub.add_parser("params", help="list every parameter with default, unit and meaning").set_defaults(func=_cmd_params)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
