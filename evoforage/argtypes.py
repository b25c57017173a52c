"""Argument types shared by every command's parser: each bad value is one line and exit 2.

Every count and size flag has a bound, so a typing slip (an extra three zeros) is refused at
once instead of filling the memory or the process table. ``workers`` is the one type of every
``--workers`` flag that starts processes: at most one worker per core of the machine unless the
user raises the bound on purpose with the ``EVOFORAGE_MAX_WORKERS`` environment variable (a
cluster node, a dask scheduler elsewhere); that variable is itself bounded by
:data:`WORKERS_CEILING`. The bounds are listed in ``docs/limits.md``; the refusals are cases in
``tests/test_hostile_input.py``.

Two conventions live here too, so that every command writes them once:

* Flags a handler parses itself (so that every bad value takes one path to one stderr line and
  exit 2) go through :func:`int_option`, which raises :class:`BadInput`.
* Where a long command's work runs is ``--executor`` and ``--scheduler``
  (:func:`add_executor_arguments`), the same two flags on every such command.
* A command's main output file is ``-o/--output`` (:func:`add_output_argument`); ``--render``
  or ``--plot`` only name a second kind of file a command writes. An older spelling of a
  command's output flag stays accepted, hidden from ``--help``, and prints one note line on
  stderr (``note: --out is now -o/--output``). The convention is on ``docs/commands.md``; its
  tests are in ``tests/test_argtypes.py``.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Callable

from evoforage.errors import ConfigError

SEED_DEFAULT = 1  # a run's seed when none is given
MAX_SEED = 2**63 - 1  # seeds are 63-bit: numpy's and the store's integers hold them
WORKERS_ENV = "EVOFORAGE_MAX_WORKERS"
WORKERS_CEILING = 4096  # the executor configuration's own limit


class BadInput(ConfigError):
    """A flag's value refused by a handler: its message is the one line printed on stderr
    before exit 2. A :class:`~evoforage.errors.ConfigError` (so a ``ValueError``): a handler
    that lets it through gets ``error: MESSAGE`` and exit 2 from ``evoforage``'s own ``main``."""

    def __init__(self, message: str):
        ValueError.__init__(self, message)
        self.source, self.line, self.field, self.message = "", None, "", message


def _bound(value: int) -> str:
    return "2**63 - 1" if value == MAX_SEED else str(value)


def int_option(value, flag: str, lo: int, hi: int) -> int:
    """A whole number in ``lo .. hi`` given to ``flag``, for a handler that parses its own flags
    (an ``int`` passes through the bound check unchanged). Raises :class:`BadInput` with
    ``FLAG must be an integer (got ...)`` or ``FLAG must be between LO and HI (got N)``."""
    if isinstance(value, bool):  # True is an int to Python, not a count to a user
        raise BadInput(f"{flag} must be an integer (got {value!r})")
    try:
        number = value if isinstance(value, int) else int(str(value).strip())
    except ValueError:
        raise BadInput(f"{flag} must be an integer (got {value!r})") from None
    if not lo <= number <= hi:
        raise BadInput(f"{flag} must be between {_bound(lo)} and {_bound(hi)} (got {number})")
    return number


class _RenamedOutput(argparse.Action):
    """An older spelling of an output flag: stores the value where ``-o/--output`` does and
    prints one note line on stderr (stdout may be ``--json``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"note: {option_string} is now -o/--output", file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_output_argument(parser: argparse.ArgumentParser, *, default: str | None = None,
                        help: str = "the file to write", aliases: tuple[str, ...] = (),
                        dest: str = "output", metavar: str | None = None,
                        required: bool = False) -> None:
    """Give ``parser`` the command's main output file: ``-o/--output``, stored as ``dest``.

    ``aliases`` are older spellings (``"--out"``, ``"--plot"``): still accepted, hidden from
    ``--help``, each printing ``note: ALIAS is now -o/--output`` on stderr when used. A
    ``required`` output is satisfied by an alias too, and giving two spellings is refused."""
    text = help if default is None else f"{help} (default {default})"
    if required and aliases:  # one of the spellings is required: argparse names only -o/--output
        group = parser.add_mutually_exclusive_group(required=True)
        group.add_argument("-o", "--output", dest=dest, metavar=metavar, help=text)
        for alias in aliases:
            group.add_argument(alias, dest=dest, metavar=metavar, action=_RenamedOutput,
                               help=argparse.SUPPRESS)
        return
    parser.add_argument("-o", "--output", dest=dest, default=default, metavar=metavar,
                        required=required, help=text)
    for alias in aliases:
        parser.add_argument(alias, dest=dest, default=default, metavar=metavar,
                            action=_RenamedOutput, help=argparse.SUPPRESS)


def add_executor_arguments(parser, kinds=("serial", "process", "dask"),
                           default: str = "process") -> None:
    """``--executor KIND`` (default: ``default``, or a run's or study file's own setting) and
    ``--scheduler tcp://HOST:PORT`` (an existing dask scheduler; it needs ``--executor
    dask``): one way to say "run this on a cluster" on every long command."""
    parser.add_argument("--executor", choices=list(kinds), default=None,
                        help=f"where the work runs (default {default})")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="an existing dask scheduler, with --executor dask (default: a "
                             "local cluster); see docs/cluster.md")


def seed_range(seeds, seed, most: int) -> range:
    """The seeds ``seed .. seed + seeds - 1`` of a handler's own ``--seeds`` (1 .. ``most``)
    and ``--seed`` (0 .. 2**63 - 1) flags; one :class:`BadInput` line when either is out of
    bounds or the last seed would pass 2**63 - 1."""
    count = int_option(seeds, "--seeds", 1, most)
    first = int_option(seed, "--seed", 0, MAX_SEED)
    if first + count - 1 > MAX_SEED:
        raise BadInput(f"--seed {first} + --seeds {count} runs past 2**63 - 1")
    return range(first, first + count)


def check_png(output, inputs=(), flag: str = "-o") -> None:
    """Before a long computation: an ``-o`` picture that must be a PNG (nothing to check for
    None), and that :func:`evoforage.outputs.check_writable` allows."""
    from evoforage.outputs import check_writable

    if output is None:
        return
    if not str(output).lower().endswith(".png"):
        raise BadInput(f"{flag} must end in .png (got {str(output)!r})")
    check_writable(output, inputs, flag)


def add_world_flags(parser, tasks: str, most_seeds: int, seeds: int = 5) -> None:
    """The ``task`` argument (a task file, or one of the shipped ``tasks``), ``--seeds``,
    ``--seed`` and ``--steps`` of a command that plays a task file's world over seeds; read
    back by :func:`world_options`."""
    parser.add_argument("task", nargs="?", default=None, metavar="TASK.yaml",
                        help=f"task file, or a shipped task ({tasks})")
    parser.add_argument("--seeds", default=seeds,
                        help=f"number of seeds, 1 .. {most_seeds} (default {seeds})")
    parser.add_argument("--seed", default=0, help="first seed, 0 .. 2**63-1 (default 0)")
    parser.add_argument("--steps", default=None, help="steps per episode (default: the task's)")


def world_options(args, load_task, max_seeds: int, max_steps: int, min_steps: int = 1):
    """A handler's seeds, world and horizon, checked before any work: ``--seeds``/``--seed``
    (:func:`seed_range`), the ``-o`` picture (:func:`check_png`; the task file is its
    input), ``--task`` (read by ``load_task``) and ``--steps`` (``min_steps .. max_steps``;
    default the task's own). Returns (seeds, task, steps)."""
    seeds = list(seed_range(args.seeds, args.seed, max_seeds))
    check_png(args.output, [args.task])
    task = load_task(args.task)
    steps = (task.steps if args.steps is None
             else int_option(args.steps, "--steps", min_steps, max_steps))
    return seeds, task, steps


def float_option(value, flag: str, lo: float, hi: float) -> float:
    """A number in ``lo .. hi`` given to ``flag``, for a handler that parses its own flags."""
    try:
        number = float(str(value).strip())
    except ValueError:
        raise BadInput(f"{flag} must be a number (got {value!r})") from None
    if not lo <= number <= hi:
        raise BadInput(f"{flag} must be between {lo:g} and {hi:g} (got {value!r})")
    return number


def executor_of(args, default: str = "process"):
    """The :class:`~evoforage.engine.evaluators.ExecutorConfig` that a command's
    ``--executor`` / ``--scheduler`` (and ``--workers``, where it has one) say, validated as
    an experiment's: a scheduler without ``--executor dask`` is one line, exit 2."""
    from evoforage.config import executor_settings, validate
    from evoforage.engine.evaluators import ExecutorConfig

    workers = getattr(args, "workers", None)  # a handler that parses its own keeps it
    return validate(ExecutorConfig, executor_settings(
        kind=getattr(args, "executor", None) or default,
        workers=workers if isinstance(workers, int) else None,
        scheduler=getattr(args, "scheduler", None)))


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {value}")
    return value


def bounded_int(low: int, high: int) -> Callable[[str], int]:
    """A whole number in ``low .. high``: the type of a count or size flag."""

    def parse(text: str) -> int:
        try:
            value = int(str(text).strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be between {low} and {high}, got {value}")
        return value

    parse.__name__ = f"int {low}..{high}"  # what argparse names in its message
    return parse


def max_workers() -> int:
    """The largest ``--workers`` accepted here: the machine's cores, or
    ``EVOFORAGE_MAX_WORKERS`` when it is set to a whole number in 1 .. 4096."""
    raw = os.environ.get(WORKERS_ENV, "").strip()
    if raw:
        try:
            value = int(raw)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{WORKERS_ENV}={raw!r} is not a whole number") from None
        if not 1 <= value <= WORKERS_CEILING:
            raise argparse.ArgumentTypeError(
                f"{WORKERS_ENV}={value} must be between 1 and {WORKERS_CEILING}")
        return value
    return os.cpu_count() or 1


def workers(text: str) -> int:
    """Worker processes: 1 .. :func:`max_workers`."""
    try:
        value = int(str(text).strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    bound = max_workers()
    if not 1 <= value <= bound:
        where = (f"{WORKERS_ENV}" if os.environ.get(WORKERS_ENV, "").strip()
                 else f"this machine's {bound} cores; set {WORKERS_ENV} to allow more")
        raise argparse.ArgumentTypeError(f"must be between 1 and {bound} ({where}), got {value}")
    return value


def workers_help(what: str = "worker processes", default: str = "one per core") -> str:
    """The help text of a ``--workers`` flag, stating its bound."""
    return (f"{what}, 1 .. the machine's cores ({os.cpu_count() or 1} here; "
            f"{WORKERS_ENV}=N raises the bound, up to {WORKERS_CEILING}) (default {default})")


def check(parse: Callable[[str], int], value, flag: str) -> int:
    """``parse(value)`` for a handler that parses its own flags: an
    ``argparse.ArgumentTypeError`` becomes ``ValueError("FLAG: message")``."""
    try:
        return parse(str(value))
    except argparse.ArgumentTypeError as err:
        raise ValueError(f"{flag} {err}") from None


def seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be between 0 and {_bound(MAX_SEED)}, got {value}")
    return value
