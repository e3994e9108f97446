"""``python -m pomsat``: the same command line as the ``pomsat`` script."""
import sys

from pomsat.runners.cli.main import main

sys.exit(main())
