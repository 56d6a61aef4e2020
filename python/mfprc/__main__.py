"""``python -m mfprc ARGS`` (and the ``mfprc`` command this package installs): the mfprc
command line, compiled into the extension, so a ``pip install`` gives the whole CLI."""

from __future__ import annotations

import signal
import sys

from . import _native


def main() -> int:
    """Runs the CLI with ``sys.argv``; answers its exit code."""
    # Ctrl-C stops the command at once, as it stops the binary (Python's own handler would
    # wait for the command to return to Python).
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    return _native.cli_main(sys.argv[1:])


if __name__ == "__main__":
    sys.exit(main())
