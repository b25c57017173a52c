"""Running ``evoforage ARGV`` in the test process, as a user's shell would see its exit code."""

from evoforage.cli import main


def run_cli(argv) -> int:
    """The exit code of ``evoforage ARGV`` (argparse's own refusals exit 2 too)."""
    try:
        return main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code
