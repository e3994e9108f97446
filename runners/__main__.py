"""``python -m pomsat.runners``: the same command line as ``pomsat``."""
import sys

from pomsat.runners.cli.main import main

sys.exit(main())
