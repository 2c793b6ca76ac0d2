"""What the command-line tests share: the animated test stage, a small resolution, and `whitted`'s
main run in-process with its output captured."""

from pathlib import Path

from whitted.cli import main

ANIM = Path(__file__).parent / "data" / "anim.usda"
SMALL = ["--res", "32", "24"]


def run(argv, capsys) -> tuple[int, str]:
    """(exit code, stdout + stderr) of `whitted argv...`."""
    code, out, err = run_split(argv, capsys)
    return code, out + err


def run_split(argv, capsys) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of `whitted argv...`."""
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err
