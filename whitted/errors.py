"""Exit codes and the usage error, shared by the command line and the batch machinery."""

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class UsageError(Exception):
    """A command-line problem found before any work (exit code 2)."""
