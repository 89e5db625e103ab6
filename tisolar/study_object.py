"""A study as one Python object: its inputs and design, its run, and every analysis of its
runs as a method returning a DataFrame — the study file is one way to build it
(:meth:`Study.from_file`), a sample of declared distributions another (:meth:`Study.sample`),
a finished folder a third (:meth:`Study.load`).

Every method works on the design's own rows (the noise replicates give only the noise floor)
and on the finished instances; a sample crossed with a grid is reduced per cell.
"""
from __future__ import annotations

from typing import Mapping, Sequence

import pandas as pd

__all__ = ["Study"]


class Study:
    """Build with :meth:`from_file`, :meth:`sample`, :meth:`design` or :meth:`load`; run with
    :meth:`run`; then :meth:`statistics`, :meth:`first_order`, :meth:`sobol`, :meth:`morris`,
    :meth:`chaos`, :meth:`maps`; :meth:`write` the study file's tables and plots, or draw one
    with :meth:`plot_distributions`, :meth:`plot_convergence`, :meth:`plot_sensitivity`,
    :meth:`plot_scatter`. ``spec`` is the :class:`tisolar.studyfile.StudySpec` (the
    runnable ``spec.study``, the maps and statistics asked for, the sampled inputs and their
    distributions), ``result`` the :class:`tisolar.study.spec.EnsembleResult` once run or loaded."""

    def __init__(self, spec, result=None, folder=None):
        self.spec, self.result, self.folder = spec, result, folder

    # -- building ------------------------------------------------------------------------------
    @classmethod
    def from_file(cls, path, **options) -> "Study":
        """A study file (TOML); ``options`` as :func:`tisolar.studyfile.load_study` (``quick``,
        ``overrides``, ``n``, ``seed``, ``limits``)."""
        from .studyfile import load_study
        return cls(load_study(path, **options))

    @classmethod
    def sample(cls, dists: Mapping[str, object], n: int, *, method: str = "lhs", seed: int = 0, copula=None,
               mc: Sequence[str] = (), **study) -> "Study":
        """``n`` rows drawn from ``dists`` (:mod:`tisolar.study.sampling`; ``copula``: a
        :class:`tisolar.study.sampling.Copula`) as an :class:`tisolar.study.ensemble.EnsembleStudy`
        (``study``: ``base``, ``t_end``, ``chunk_size``, … ); ``mc``: the columns that
        :meth:`statistics` takes by default."""
        from .study.sampling import sample
        from .study.spec import EnsembleStudy
        from .studyfile import StudySpec
        table = sample(method, dists, n, seed, copula)
        return cls(StudySpec(study=EnsembleStudy(params=table, seed=seed, **study),
                             mc={"columns": list(mc)} if mc else {}, sampled=list(dists), dists=dict(dists)))

    @classmethod
    def design(cls, design, dists: Mapping[str, object], *, outputs: Sequence[str] = (), **study) -> "Study":
        """A Saltelli (:func:`tisolar.study.sensitivity.saltelli_design`) or Morris
        (:func:`tisolar.study.screening.morris_design`) design as a study whose :meth:`sobol` or
        :meth:`morris` reads its runs back in design order."""
        from .study.spec import EnsembleStudy
        from .studyfile import StudySpec
        return cls(StudySpec(study=EnsembleStudy(params=design.table, **study),
                             sensitivity=dict(design=design, outputs=list(outputs)), sampled=list(dists),
                             dists=dict(dists)))

    @classmethod
    def load(cls, folder, study_file=None, **options) -> "Study":
        """A finished study folder (:func:`tisolar.load`, every file checked), with its study
        file (the one recorded in the folder's metadata is re-read when ``study_file`` is not
        given) so that the analyses know its design."""
        from .loading import load
        res = load(folder)
        if study_file is not None:
            study = cls.from_file(study_file, **options)
        else:
            import tempfile
            from pathlib import Path
            text = res.metadata.get("study_file") or ""
            if not text:
                from .study.spec import StudyError
                raise StudyError(f"{folder}: the result records no study file (run from Python?): give study_file=")
            with tempfile.TemporaryDirectory() as tmp:
                f = Path(tmp) / f"{res.metadata.get('study', 'study')}.toml"
                f.write_text(text)
                # the folder does not say whether it ran --quick: the fingerprint does
                tries = [dict(options)] + ([dict(options, quick=True)] if "quick" not in options else [])
                for opts in tries:
                    try:
                        study = cls.from_file(f, **opts)
                    except ValueError:
                        continue
                    if study.spec.study.fingerprint() == res.metadata.get("fingerprint"):
                        break
                else:
                    from .study.spec import StudyError
                    raise StudyError(f"{folder}: its recorded study file does not give the study that ran "
                                     "(a table file beside it, or --set/--n/--seed on the command line?): "
                                     "give study_file= and the options it ran with")
        study.result, study.folder = res, folder
        return study

    # -- running -------------------------------------------------------------------------------
    def run(self, out=None, **options) -> "Study":
        """Run it (:func:`tisolar.study.ensemble.run_ensemble`; ``options``: ``resume``, ``progress``,
        ``scheduler`` …); with ``out`` the study file's reductions are written there too."""
        from .study.ensemble import run_ensemble
        finish = None
        if out is not None:
            from pathlib import Path

            from .study.reductions import write_study_reductions
            finish = lambda r: write_study_reductions(self.spec, r, Path(out))  # noqa: E731
        self.result = run_ensemble(self.spec.study, out_dir=out, finish=finish, **options)
        self.folder = out
        return self

    @property
    def summary(self) -> pd.DataFrame:
        """The design's own rows of the summary (noise replicates left out)."""
        from .study.reductions import design_rows
        if self.result is None:
            from .study.spec import StudyError
            raise StudyError("the study has not run: call .run() (or build it with Study.load)")
        return design_rows(self.result.summary)

    def _finished(self) -> pd.DataFrame:
        s = self.summary
        return s[s["status"] == "finished"]

    # -- analyses ------------------------------------------------------------------------------
    def statistics(self, columns: Sequence[str] | None = None, exceed: Mapping[str, float] | None = None) -> pd.DataFrame:
        """Mean, std, quantiles with their intervals and P(> threshold) of ``columns`` (default:
        the study's ``[mc]`` columns), per cell where a sample is crossed with a grid."""
        from .study.reductions import _per_cell
        from .study.tables import mc_statistics
        s = self.summary
        columns = self._mc_columns(columns, s)
        if self.spec.cells:
            return _per_cell(s, self.spec.cells, lambda m: mc_statistics(m, columns, exceed))
        return mc_statistics(s, columns, exceed)

    def first_order(self, output: str, **options) -> pd.DataFrame:
        """First-order Sobol indices of ``output`` from the sample itself (EASI,
        :func:`tisolar.study.sensitivity.first_order_given_data`)."""
        from .study.sensitivity import first_order_given_data
        return first_order_given_data(self._finished(), self._inputs(), output, **options)

    def sobol(self, output: str, **options) -> pd.DataFrame:
        """S1 and ST of ``output`` from the study's Saltelli design (:func:`tisolar.study.sensitivity.sobol_indices`)."""
        from .study.sensitivity import SaltelliDesign, sobol_indices
        design = self._design(SaltelliDesign, "a Saltelli design ([sensitivity] method = 'sobol')")
        return sobol_indices(design, self._in_design_order(output), **options)

    def morris(self, output: str, **options) -> pd.DataFrame:
        """μ*, σ of ``output``'s elementary effects from the study's Morris design."""
        from .study.screening import MorrisDesign
        design = self._design(MorrisDesign, "a Morris design ([sensitivity] method = 'morris')")
        return design.analyze(self._in_design_order(output), **options)

    def chaos(self, output: str, **options):
        """A polynomial chaos of ``output`` fitted to the sample's runs
        (:func:`tisolar.study.surrogate.chaos_indices`: S1, ST, S2 with intervals, Q²)."""
        from .study.surrogate import chaos_indices
        return chaos_indices(self._finished(), self._inputs(), output, self.spec.dists, **options)

    def kriging(self, output: str, **options):
        """A Gaussian process of ``output`` fitted to the sample's runs
        (:func:`tisolar.study.surrogate.kriging_indices`: S1, ST with intervals, Q²)."""
        from .study.surrogate import kriging_indices
        return kriging_indices(self._finished(), self._inputs(), output, self.spec.dists, **options)

    def maps(self) -> dict[str, pd.DataFrame]:
        """The study file's maps (``wear``, ``stability``) over the finished runs."""
        from .study.reductions import random_members
        from .study.tables import stability_map, wear_map
        out, s = {}, self.summary
        if "wear" in self.spec.maps:
            m = self.spec.maps["wear"]
            out["wear"] = wear_map(s, m["x"], m.get("y"), m.get("value", "max_wear_depth"),
                                   random_members=random_members(self.spec, [m["x"], m.get("y")]))
        if "stability" in self.spec.maps:
            m = self.spec.maps["stability"]
            out["stability"] = stability_map(s, m["x"], m["y"], random_members=random_members(self.spec, [m["x"], m["y"]]))
        return out

    # -- files and plots ------------------------------------------------------------------------
    def write(self, out) -> list:
        """The study file's tables and plots of this result into the folder ``out`` (created if
        need be), as ``tisolar ensemble`` writes them after its run (a precision target's history
        aside); the files written."""
        from pathlib import Path

        from .study.reductions import write_study_reductions
        _ = self.summary                               # StudyError if the study has not run
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        return write_study_reductions(self.spec, self.result, out)

    def plot_distributions(self, path, columns: Sequence[str] | None = None):
        """Histogram and ECDF with its 95 % band of each of ``columns`` (default: the study's
        ``[mc]`` columns), the ``[mc.exceed]`` thresholds drawn; the PNG's path."""
        from .io.plotting import plot_distributions
        self._pooled("distributions")
        s = self.summary
        return plot_distributions(s, self._mc_columns(columns, s), path, thresholds=self.spec.mc.get("exceed"))

    def plot_convergence(self, path, columns: Sequence[str] | None = None):
        """Each statistic's running estimate and 95 % interval against the members used: was
        n enough? (``columns`` as :meth:`plot_distributions`); the PNG's path."""
        from .study.reductions import convergence_figure
        self._pooled("convergence")
        s = self.summary
        return convergence_figure(s, self._mc_columns(columns, s), self.spec.mc.get("exceed"), path)[1]

    def plot_sensitivity(self, output: str, path, *, method: str = "first_order", **options):
        """The indices of ``output`` by ``method`` — ``first_order`` (from the sample), ``sobol``
        (S1 and ST of a Saltelli design), ``morris`` (μ* and σ) — with their intervals, as the
        method of that name returns them (``options`` go to it); the PNG's path."""
        from .io.plotting import plot_morris, plot_sobol
        from .io.units import axis_label
        methods = {"first_order": self.first_order, "sobol": self.sobol, "morris": self.morris}
        if method not in methods:
            from .arguments import ArgumentError
            raise ArgumentError(f"method = {method!r}: one of {', '.join(methods)}")
        table = methods[method](output, **options)
        plot = plot_morris if method == "morris" else plot_sobol
        return plot(table, path, output_label=axis_label(output))

    def plot_scatter(self, output: str, path):
        """``output`` against each sampled input over the finished runs; the PNG's path."""
        from .io.plotting import plot_input_scatter
        from .io.units import axis_label
        self._pooled("scatter")
        return plot_input_scatter(self._finished(), self._inputs(), output, path, output_label=axis_label(output))

    # -- helpers -------------------------------------------------------------------------------
    def _pooled(self, what: str) -> None:
        """A sample crossed with a grid has no pooled plot: it would mix the grid's own spread
        into every member's distribution (the study file's reductions draw none either)."""
        if self.spec.cells:
            from .arguments import ArgumentError
            raise ArgumentError(f"a sample crossed with a grid ({', '.join(self.spec.cells)}): no pooled {what} plot; "
                                "statistics() gives each cell's, or plot one cell's members with tisolar.io.plotting")

    def _mc_columns(self, columns, summary) -> list[str]:
        """``columns``, or the study's ``[mc]`` columns, each checked to be in ``summary``."""
        columns = list(columns or self.spec.mc.get("columns", []))
        if not columns:
            from .arguments import ArgumentError
            raise ArgumentError("columns: give the summary columns (the study asks for no [mc] columns)")
        missing = [c for c in columns if c not in summary.columns]
        if missing:
            from .arguments import ArgumentError
            raise ArgumentError(f"columns: {', '.join(missing)} not in the summary")
        return columns

    def _inputs(self) -> list[str]:
        if not self.spec.sampled:
            from .arguments import ArgumentError
            raise ArgumentError("the study samples no inputs ([sample] or Study.sample): no indices to estimate")
        return list(self.spec.sampled)

    def _design(self, kind, what: str):
        design = self.spec.sensitivity.get("design")
        if not isinstance(design, kind):
            from .arguments import ArgumentError
            raise ArgumentError(f"the study is not {what}")
        return design

    def _in_design_order(self, output: str):
        from .study.reductions import in_run_order
        return in_run_order(self.summary, output)
