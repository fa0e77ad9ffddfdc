"""``python -m gutlab`` is the ``gutlab`` command."""

from gutlab.cli import main

main()
