"""``python -m nfgen``: the same as the ``nfgen`` command."""

from nfgen.cli import entry

entry()
