"""How a command ends on a fault: Ctrl-C and SIGTERM (raised where Python next runs, so that
temporaries are removed and the folder is released on the way out), a full disk, and the one
line that says what was kept and how to go on (``--resume`` continues a study or a life study
from its checkpoints); tisolar's own warnings as one ``warning:`` line."""
from __future__ import annotations

import signal
import sys
from pathlib import Path

__all__ = ["Terminated", "terminate_as_interrupt", "way_on", "show_warning"]


def show_warning(message, category, filename, lineno, file=None, line=None):
    """tisolar's own warnings as one ``warning:`` line; others as Python shows them."""
    import warnings

    from .params.relevance import InertParameterWarning
    from .study.spec import StudyWarning
    if issubclass(category, (InertParameterWarning, StudyWarning)):
        print(f"warning: {message}", file=file or sys.stderr)
    else:
        (file or sys.stderr).write(warnings.formatwarning(message, category, filename, lineno, line))


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Python next runs (between two kernel launches), so that the job
    ends as on Ctrl-C: temporaries removed, the folder released, one line saying how to go on."""


def terminate_as_interrupt():
    """Make SIGTERM raise :class:`Terminated` in the main thread; returns the previous handler
    (None where signals cannot be set: not the main thread)."""
    def handler(signum, frame):
        raise Terminated()
    try:
        return signal.signal(signal.SIGTERM, handler)
    except ValueError:
        return None


def way_on(args, argv) -> str:
    """What a user can do after a fault: for a study or a life study, what is checkpointed and
    that ``--resume`` continues from it."""
    out = getattr(args, "out", None)
    command = getattr(args, "command", None)
    if out is None or command not in ("ensemble", "life"):
        return "nothing was kept of the file being written; run the command again"
    if command == "ensemble":
        from .study.shards import checkpoint_count
        folder, done, unit = Path(out) / "chunks", checkpoint_count(Path(out)), "shard(s)"
    else:
        from .life.checkpoints import checkpoint_count
        folder = Path(out) / "life"
        done, unit = checkpoint_count(folder), "life update(s)"
    import shlex
    again = shlex.join(argv) if argv else f"{command} … --out {out}"
    if "--resume" not in again.split():
        again += " --resume"
    return f"{done} {unit} are checkpointed in {folder}; `tisolar {again}` continues from them"
