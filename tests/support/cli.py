"""Running the command line in-process in tests."""

from __future__ import annotations

from workbench.cli import main


def one_line_error(capsys, argv: list[str]) -> str:
    """Run ``workbench ARGV``; require exit code 2 and one ``error:`` line on stderr, and return it."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("error: ")
    return err
