"""``python -m nfgen``: the same as the ``nfgen`` command."""

import sys

from nfgen.cli import main

sys.exit(main())
