"""CLI commands; each module registers its command with :func:`nfgen.cli.command`."""

from nfgen.commands import evaluate, generate  # noqa: F401
