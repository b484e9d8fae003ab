"""``python -m inscomp.cli``: the command line."""

from inscomp.cli.app import main

main()
