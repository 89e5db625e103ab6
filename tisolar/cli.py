"""Command line: ``tisolar run | validate | ensemble | life | paper | presets | params | serve``."""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
from pathlib import Path

__all__ = ["main", "parse_value"]


def parse_value(text: str):
    """``--set`` values: true/false, none, numbers, bounded arithmetic with ``pi``/``deg``
    (``0.75*pi``, see :mod:`tisolar.expr`), or words (``clearance``).

    Raises:
        ExprError: the text is meant as a number (digits, operators, known constants) but is
            not an accepted one (``1/0``, ``9**9**9``, ``2**10000``).
    """
    from .expr import evaluate, looks_numeric
    low = text.strip().lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    if low in ("none", "null"):
        return None
    for number in (int, float):
        with contextlib.suppress(ValueError):
            return number(text)
    if looks_numeric(text):
        return evaluate(text)
    return text


class UsageError(Exception):
    """A bad argument or input: printed as one ``error:`` line, exit code 2, nothing written."""


def _overrides(pairs):
    from .expr import ExprError
    out = {}
    for item in pairs or []:
        if "=" not in item:
            raise UsageError(f"--set expects section.field=value, got {item!r}")
        k, v = item.split("=", 1)
        k = k.strip()
        if k in out:
            raise UsageError(f"--set {k} is given twice")
        try:
            out[k] = parse_value(v)
        except ExprError as e:
            raise UsageError(f"--set {k}: {e}") from None
    return out


def _limits(args):
    from .sim.limits import Limits
    return Limits(max_instances=getattr(args, "max_instances", None), max_memory_gb=args.max_memory_gb,
                  max_disk_gb=args.max_disk_gb)


def _hold(out, kind, args, identity=None):
    """Take the output folder before any work (:class:`tisolar.io.outdir.OutDir`)."""
    from .io.outdir import OutDir
    return OutDir(out, kind, identity=identity, force=getattr(args, "force", False)).acquire()


def _cmd_run(args) -> int:
    from .sim.dims import OUTPUT_NAMES
    from .sim.limits import check_job, estimate_job
    from .params import preset
    from .sim.runner import simulate
    given = _overrides(args.set)
    p = preset(args.model, given)
    from .params.relevance import warn_inert
    for key in given:
        warn_inert(f"--set {key}", key, [p])
    if args.output_dt > args.t_end:
        raise UsageError(f"--output-dt {args.output_dt:g} s is longer than --t-end {args.t_end:g} s")
    check_job(estimate_job(instances=1, batch=1, t_end=args.t_end, output_dt=args.output_dt,
                           output_count=len(OUTPUT_NAMES), clearance_fraction=float(p.joint.kind == "clearance")),
              _limits(args), what=f"--t-end {args.t_end:g} s at --output-dt {args.output_dt:g} s")
    holder = _hold(args.out, "run", args)
    try:
        res = simulate(p, t_end=args.t_end, output_dt=args.output_dt, arch=args.arch,
                       progress=not args.quiet, names=[args.model], limits=_limits(args))
        files = res.save(args.out)
    finally:
        holder.release()
    s = res.summary.iloc[0]
    when = (f"failed at t = {s['fail_time']:.6g} s ({s['fail_reason']})" if s["status"] == "failed"
            else f"{s['status']} at t = {args.t_end} s")
    print(f"{args.model}: {when}; {int(s['steps'])} steps, "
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
    from .validation.ladder import CASES, run_ladder, select_cases
    only = [o.strip() for o in args.only.split(",") if o.strip()] if args.only is not None else None
    if only is not None:
        unknown = [o for o in only if not select_cases([o])]
        if unknown or not only:
            raise UsageError(f"--only {args.only!r}: no validation case matches {', '.join(map(repr, unknown)) or 'nothing'}; "
                             f"cases: {', '.join(CASES)}")
    holder = _hold(args.out, "validation", args)
    try:
        records = run_ladder(Path(args.out), only=only, progress=not args.quiet)
    finally:
        holder.release()
    failed = [r for r in records if not r.passed]
    print(f"{len(records) - len(failed)}/{len(records)} validation records passed; "
          f"report in {Path(args.out) / 'report.md'}")
    for r in failed:
        print(f"  FAILED {r.name}: value {r.value:.6g} vs reference {r.reference:.6g} "
              f"(rel. error {r.rel_error:.3g} > tolerance {r.tolerance:.3g})")
    return 0 if not failed else 1


def _cmd_ensemble(args) -> int:
    from .study.ensemble import run_ensemble
    from .study.reductions import write_study_reductions
    from .studyfile import load_study
    if args.scheduler != "dask" and (args.address or args.workers or args.worker_threads):
        raise UsageError("--address/--workers/--worker-threads need --scheduler dask")
    if args.address and args.workers:
        raise UsageError("--workers starts a local cluster; it cannot be combined with --address")
    spec = load_study(args.study, quick=args.quick, limits=_limits(args), overrides=_overrides(args.set),
                      n=args.n, seed=args.seed)
    if spec.life:
        raise UsageError(f"{args.study} is a life study ([life]): run it with `tisolar life`")
    out = Path(args.out)
    dask_opts = {}
    if args.scheduler == "dask":
        from .study.scaleout import require_distributed
        require_distributed()
        dask_opts = dict(address=args.address, cpu_threads=args.worker_threads)
        if args.address is None:
            dask_opts["n_workers"] = args.workers
    written: list[Path] = []
    from .study.analyses import PrecisionTarget
    target = PrecisionTarget(spec.mc["target"]) if spec.mc.get("target") else None
    res = run_ensemble(spec.study, arch=args.arch, out_dir=out, resume=args.resume, progress=not args.quiet,
                       scheduler=args.scheduler, limits=_limits(args), force=args.force, stop=target,
                       finish=lambda r: written.extend(write_study_reductions(spec, r, out, target=target)),
                       **dask_opts)
    s = res.summary
    planned = res.metadata.get("planned_instance_count")
    print(f"{spec.study.name}: {len(s)} instances" + (f" of {planned} planned (the [mc] target was met)" if planned
                                                      else "") + f", {int((s['status'] == 'finished').sum())} "
          f"finished, {int((s['status'] == 'failed').sum())} failed; wall {res.wall_time:.1f} s")
    from .study.shards import shard_report
    report = shard_report(res.shards)
    if report:
        print(f"  {report}; table: {out / 'shards.csv'}")
    for f in dict.fromkeys(list(res.files.values()) + written):
        print(f"  wrote {f}")
    return 0 if (s["status"] == "finished").any() else 1


def _cmd_life(args) -> int:
    from .life.mission import run_life
    from .life.reports import write_life_reductions
    from .studyfile import load_study
    spec = load_study(args.study, quick=args.quick, limits=_limits(args), overrides=_overrides(args.set))
    if not spec.life:
        raise UsageError(f"{args.study}: no [life] table; `tisolar ensemble` runs it")
    out = Path(args.out)
    written: list[Path] = []
    res = run_life(spec.study, spec.life["settings"], arch=args.arch, out_dir=out, resume=args.resume,
                   progress=not args.quiet, force=args.force,
                   finish=lambda r: written.extend(write_life_reductions(spec, r, out)))
    s = res.summary
    print(f"{spec.study.name}: {len(s)} instances over {spec.life['settings'].cycles:.4g} cycles, "
          f"{int((s['life_status'] == 'finished').sum())} finished; {len(res.updates)} duty cycles simulated, "
          f"deepest wear {s['life_wear_depth'].max():.3g} m; wall {res.wall_time:.1f} s")
    for f in dict.fromkeys(list(res.files.values()) + written):
        print(f"  wrote {f}")
    return 0


def _cmd_paper(args) -> int:
    from .paper import FIGURES, run_paper
    figs = None
    if args.figures is not None:
        try:
            figs = [int(f) for f in args.figures.split(",")]
        except ValueError:
            raise UsageError(f"--figures {args.figures!r}: comma-separated figure numbers, e.g. 4,19,20") from None
        if not set(figs) <= set(FIGURES):
            raise UsageError(f"--figures: the paper's figures are {FIGURES[0]}–{FIGURES[-1]}")
    holder = _hold(args.out, "paper", args)
    try:
        res, claims, files = run_paper(args.out, t_end=args.t_end, figures=figs, progress=not args.quiet,
                                       arch=args.arch)
    finally:
        holder.release()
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
    from .params.sections import parameter_lines
    print("\n".join(parameter_lines()))
    return 0


def _seconds(text: str) -> float:
    """argparse type: a finite time > 0 [s], as a number or an expression."""
    return _positive(text, "a finite time > 0 [s]")


def _positive(text: str, what: str = "a finite number > 0") -> float:
    from .expr import ExprError
    try:
        v = parse_value(text)
    except ExprError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not v > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: {what} is required")
    return float(v)


def _integer(minimum: int):
    """argparse type: an integer >= ``minimum``."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: an integer >= {minimum} is required")
        return v
    return parse


_count, _natural = _integer(1), _integer(0)


def _common(p, *, out: str, arch: str | None = "cpu", force: bool = True, limits: bool = True) -> None:
    """The options every writing command shares; ``arch=None``: no --arch, ``"study"``: the
    study file's arch by default."""
    from .sim.backend import ARCHES, COMPILE_MODES
    p.add_argument("--out", default=out, help="output folder")
    if arch is not None:
        p.add_argument("--arch", default=None if arch == "study" else arch, choices=ARCHES,
                       help="Taichi arch" + (" (default: the study's arch, else cpu)" if arch == "study" else ""))
        p.add_argument("--compile", default=None, choices=COMPILE_MODES,
                       help="kernel compilation: fast (short cold compile, slower steps), optimized, or auto "
                            "(optimized from 20,000 instance-seconds; default: TISOLAR_COMPILE, else auto)")
    if force:
        p.add_argument("--force", action="store_true",
                       help="write into a folder tisolar did not make or that holds another kind of job")
    if limits:
        p.add_argument("--max-memory-gb", type=_positive, default=None,
                       help="refuse a batch whose recorded outputs need more memory [GiB] (default 8, "
                            "or TISOLAR_MAX_MEMORY_GB)")
        p.add_argument("--max-disk-gb", type=_positive, default=None,
                       help="refuse a job whose tables need more disk [GiB] (default 20, or TISOLAR_MAX_DISK_GB)")
    p.add_argument("--quiet", action="store_true", help="no progress lines, no Taichi banner")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, except flags, unset options and helps that state their own."""

    def _get_help_string(self, action):
        if action.default in (None, False) or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    from ._version import __version__
    fmt = _HelpFormatter
    ap = argparse.ArgumentParser(prog="tisolar", description=__doc__, formatter_class=fmt)
    ap.add_argument("--version", action="version", version=f"tisolar {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="simulate one model and write Parquet tables and a plot", formatter_class=fmt)
    r.add_argument("--model", default="III", help="preset name (see `tisolar presets`)")
    r.add_argument("--t-end", type=_seconds, default=20.0, help="end time [s]")
    r.add_argument("--output-dt", type=_seconds, default=0.05, help="output interval [s]")
    r.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE",
                   help="override a parameter (repeatable), e.g. spring.preload_angle=0.5*pi")
    _common(r, out="out/run")
    r.set_defaults(func=_cmd_run)
    v = sub.add_parser("validate", help="run the validation ladder and write a report", formatter_class=fmt)
    v.add_argument("--only", help="comma-separated case names or prefixes (see the report for the names)")
    _common(v, out="out/validation", arch=None, limits=False)
    v.set_defaults(func=_cmd_validate)
    e = sub.add_parser("ensemble", help="run a study file (TOML): tables, maps, plots", formatter_class=fmt)
    e.add_argument("study", help="study file, e.g. studies/wear_vs_clearance.toml")
    e.add_argument("--resume", action="store_true", help="continue an interrupted study from its checkpoints")
    e.add_argument("--quick", action="store_true", help="the study's small [quick] variant")
    e.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE",
                   help="override a parameter of every instance (on top of the file's [overrides])")
    e.add_argument("--n", type=_count, help="samples (replaces the file's [sample] n)")
    e.add_argument("--seed", type=_natural, help="sampler seed (replaces the file's seed)")
    e.add_argument("--max-instances", type=_count, default=None,
                   help="refuse a study of more instances (default 1,000,000, or TISOLAR_MAX_INSTANCES)")
    e.add_argument("--scheduler", choices=("local", "dask"), default="local",
                   help="local: shards one after another here; dask: shards as Dask tasks")
    e.add_argument("--address", help="Dask scheduler, tcp://HOST:PORT (default: start a LocalCluster)")
    e.add_argument("--workers", type=_count, help="LocalCluster worker processes (default: one per core)")
    e.add_argument("--worker-threads", type=_count, help="Taichi CPU threads per Dask worker")
    _common(e, out="out/study", arch="study")
    e.set_defaults(func=_cmd_ensemble)
    lf = sub.add_parser("life", help="wear over a mission: a study file with [life] (duty cycles on the worn "
                        "sleeve, extrapolated)", formatter_class=fmt)
    lf.add_argument("study", help="study file with a [life] table, e.g. studies/wear_life.toml")
    lf.add_argument("--resume", action="store_true", help="continue from the last update's checkpoint")
    lf.add_argument("--quick", action="store_true", help="the study's small [quick] variant")
    lf.add_argument("--set", action="append", metavar="SECTION.FIELD=VALUE",
                    help="override a parameter of every instance (on top of the file's [overrides])")
    _common(lf, out="out/life", arch="study")
    lf.set_defaults(func=_cmd_life)
    pp = sub.add_parser("paper", help="all nine models as one batch: the paper's Figs 4–20 and claims",
                        formatter_class=fmt)
    pp.add_argument("--t-end", type=_seconds, default=120.0, help="end time [s]")
    pp.add_argument("--figures", help="comma-separated figure numbers (default: 4–20)")
    _common(pp, out="out/paper", limits=False)
    pp.set_defaults(func=_cmd_paper)
    sub.add_parser("presets", help="list the models").set_defaults(func=_cmd_presets)
    sub.add_parser("params", help="list every parameter with default, unit and meaning").set_defaults(func=_cmd_params)
    from .server import add_parser
    add_parser(sub, fmt, _positive, main)
    return ap


def main(argv=None) -> int:
    """Run the command line; a bad input is one ``error:`` line on stderr and exit code 2,
    before Taichi starts and before anything is written."""
    from .expr import ExprError
    from .sim.limits import LimitError
    from .io.outdir import OutDirError
    from .params import ParamError
    argv = list(argv) if argv is not None else sys.argv[1:]
    from .server import forward
    if (served := forward(argv)) is not None:       # in this environment's `tisolar serve`, where one runs
        return served
    args = build_parser().parse_args(argv)
    if getattr(args, "quiet", False):
        # Taichi prints its banner on stdout when it is first imported
        os.environ["ENABLE_TAICHI_HEADER_PRINT"] = "0"
    if getattr(args, "compile", None):
        os.environ["TISOLAR_COMPILE"] = args.compile      # the process and the workers it starts
    from .sim.backend import compile_mode
    try:
        compile_mode()                                    # a bad TISOLAR_COMPILE, before any work
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    from .io.files import WriteError
    from .io.manifest import ResultError
    from .study.spec import StudyError
    from .studyfile import StudyFileError
    from .faults import Terminated, show_warning, terminate_as_interrupt, way_on
    previous_term = terminate_as_interrupt()
    import warnings
    previous_show = warnings.showwarning
    warnings.showwarning = show_warning
    try:
        return args.func(args)
    except BrokenPipeError:
        # `tisolar params | head`: the reader has gone (a ConnectionError: before those); say nothing more
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")
        return 0
    except (UsageError, ParamError, StudyFileError, StudyError, LimitError, OutDirError, ExprError,
            FileExistsError, ConnectionError, ResultError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except WriteError as e:
        print(f"error: {e}; {way_on(args, argv)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        what = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted (Ctrl-C)"
        print(f"\nerror: {what}; {way_on(args, argv)}", file=sys.stderr)
        return 143 if isinstance(e, Terminated) else 130
    except ImportError as e:
        if "distributed" in str(e):
            print(f"error: {e}", file=sys.stderr)
            return 2
        raise
    finally:
        warnings.showwarning = previous_show
        if previous_term is not None:
            signal.signal(signal.SIGTERM, previous_term)


if __name__ == "__main__":
    sys.exit(main())
