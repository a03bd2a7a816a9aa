"""nfgen: navigation-function control of differential-drive robots, derived and generated."""

__version__ = "0.1.0"
