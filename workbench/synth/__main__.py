"""``python -m workbench.synth RIG_DIR ...`` — the same as ``workbench synth``."""

import argparse
import sys

from workbench.errors import EXIT_BAD_INPUT, InputError
from workbench.synth.cli import HELP, add_arguments, main

if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="python -m workbench.synth", description=HELP)
    add_arguments(parser)
    try:
        sys.exit(main(parser.parse_args()))
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
