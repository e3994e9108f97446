"""``python -m pomsat``: the same command line as the ``pomsat`` script."""
import sys

from pomsat.runners.cli import main

sys.exit(main())
