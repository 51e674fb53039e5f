"""`python -m concretize.cli`: the command line."""

import sys

from concretize.cli import main

sys.exit(main())
