"""The ``exotraj`` command line: one module per command; the only place that parses argv,
prints and picks exit codes. Heavy stages are imported inside the commands, so ``--help`` is fast.
"""

from exotraj.cli.common import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_INVALID, EXIT_OK
from exotraj.cli.main import main

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_INVALID", "EXIT_OK", "main"]
