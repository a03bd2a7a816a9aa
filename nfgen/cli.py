"""The ``nfgen`` command line: the user's interface and the scripting interface.

Every command takes an optional world file (default: the bundled paper world) and
``--json``. Exit codes: 0 ok, 1 a check failed, 2 bad input. Errors are one message that
names the place and the fix, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import stat
import sys
from collections.abc import Sequence
from pathlib import Path

from nfgen.errors import (
    EXIT_CHECK_FAILED,
    EXIT_OK,
    ArgumentError,
    NfgenError,
    UsageError,
    WorldError,
)
from nfgen.world import (
    MAX_WORLD_BYTES,
    World,
    check_name,
    default_world,
    parse_world,
    world_name_from_filename,
)

# -- shared argument handling -------------------------------------------------------------


def add_world_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "world",
        nargs="?",
        default=None,
        help="world file (TOML); default: the bundled paper world",
    )
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")


def load_world(path: str | None, name: str | None = None) -> World:
    """Read and validate a world file; None gives the bundled paper world."""
    if name is not None and not name:
        check_name(name)  # --name "": refused with the rule, not silently ignored
    if path is None:
        world = default_world()
        if name:
            from dataclasses import replace

            world = replace(world, name=check_name(name))
        return world
    data = read_world_file(path)
    if not name:
        name = world_name_from_filename(Path(path).name)
        try:
            check_name(name)
        except WorldError:
            raise WorldError(
                path,
                f"the world name {name!r} derived from the file name is not usable as a C "
                "prefix (names ending in '_float' are reserved for the single-precision code)",
                "rename the file or give --name NAME",
            ) from None
    world = parse_world(data, source=path, name=name)
    for text in world.warnings:  # a world that generated code may refuse (issue #17)
        print(f"nfgen: warning: {path}: {text}", file=sys.stderr)
    return world


def _too_big(path: str, size: int) -> WorldError:
    return WorldError(
        path,
        f"file is {size} bytes, more than the {MAX_WORLD_BYTES}-byte limit",
        "a world file holds a few tables and at most 4096 obstacles; check it is the right file",
    )


def read_world_file(path: str) -> bytes:
    """The bytes of a world file, refusing directories, devices, FIFOs and huge files.

    The file is opened without blocking (a FIFO would wait for a writer) and checked on
    the open descriptor; at most MAX_WORLD_BYTES + 1 bytes are ever read.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        raise WorldError(
            path, "world file not found", "give the path of an existing .toml file"
        ) from None
    except OSError as exc:
        raise WorldError(
            path, f"cannot be read ({exc.strerror})", "check the path and the file's permissions"
        ) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise WorldError(
                path, "is a directory, not a world file", "give the path of a .toml file"
            )
        if not stat.S_ISREG(st.st_mode):
            raise WorldError(
                path,
                "is not a regular file (a device, FIFO or socket)",
                "give the path of a .toml file",
            )
        if st.st_size > MAX_WORLD_BYTES:
            raise _too_big(path, st.st_size)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(MAX_WORLD_BYTES + 1)
    except OSError as exc:
        raise WorldError(
            path, f"cannot be read ({exc.strerror})", "check the file's permissions"
        ) from None
    finally:
        os.close(fd)
    if len(data) > MAX_WORLD_BYTES:  # the file grew after the size check
        raise _too_big(path, len(data))
    return data


def parse_numbers(text: str, count: int, place: str, what: str) -> tuple[float, ...]:
    parts = text.split(",")
    try:
        values = tuple(float(v) for v in parts)
    except ValueError:
        raise UsageError(
            place, f"{text!r} is not {count} comma-separated numbers", f"give {what}"
        ) from None
    if len(values) != count:
        raise UsageError(
            place, f"{text!r} has {len(values)} numbers, expected {count}", f"give {what}"
        )
    if not all(v == v and abs(v) != float("inf") for v in values):
        raise UsageError(place, f"{text!r} contains NaN or Inf", f"give {what} as finite numbers")
    return values


#: The flag that sets each library parameter: an ArgumentError from library code is
#: reported under the flag (the libraries name their own parameters, not the CLI's).
OPTION_OF = {
    "pose": "--pose",
    "q0": "--at",
    "start": "--start",
    "n": "--random",
    "nx": "--grid",
    "ny": "--grid",
    "nth": "--grid",
    "nx, ny, nth": "--grid",
    "workers": "--workers",
    "client": "--scheduler",
    "precision": "--precision",
    "SimOptions.algorithm": "--algorithm",
    "SimOptions.rate": "--rate",
    "SimOptions.duration": "--duration",
    "SimOptions.noise_sigma": "--noise",
    "SimOptions.quantum": "--quantum",
    "SimOptions.eps_s": "--saddle",
    "SimOptions.substeps": "--substeps",
    "SimOptions.seed": "--seed",
    "seed": "--seed",
}


def as_usage_error(err: ArgumentError, flags: frozenset[str] = frozenset()) -> NfgenError:
    """``err`` under the flag of the command (in ``flags``) that set the value; unchanged
    when none did (e.g. a pose the command chose itself)."""
    flag = OPTION_OF.get(err.place)
    if isinstance(err, UsageError) or flag not in flags:
        return err
    return UsageError(flag, err.problem, err.fix)


def emit(args: argparse.Namespace, payload: object, text: str) -> None:
    """Print ``payload`` as JSON with --json, else the human-readable ``text``."""
    if getattr(args, "json", False):
        print(json.dumps(payload, indent=2, allow_nan=False))
    else:
        print(text)


def emit_failed(args: argparse.Namespace, payload: dict, text: str, err: NfgenError) -> int:
    """Report a failed check once: with --json one document whose ``error`` key holds it
    (never a second JSON document after the payload), else the text; the message on stderr.
    """
    if getattr(args, "json", False):
        print(json.dumps(payload | {"error": err.as_json()}, indent=2, allow_nan=False))
    elif text:
        print(text)
    print(f"nfgen {args.command}: {_label(err)}: {err.message}", file=sys.stderr)
    return err.exit_code


def _label(err: NfgenError) -> str:
    """How stderr names a failure: exit 1 a check that failed, exit 2 bad input."""
    return "check failed" if err.exit_code == EXIT_CHECK_FAILED else "error"


# -- main --------------------------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    """argparse's parser; with --json among the arguments a usage error is also printed
    as the JSON error document on stdout, as every other error is (scripts read stdout)."""

    json_output = False
    #: The options of the command line given whose value is a comma-separated vector
    #: (their metavar has a comma, e.g. --pose X,Y,TH), for the hint of _vector_hint.
    vector_options: tuple[str, ...] = ()

    def error(self, message: str):  # type: ignore[override]
        hint = _vector_hint(message, self.vector_options)
        fix = hint or f"see {self.prog} --help"
        if self.json_output:
            doc = {"place": "arguments", "problem": message, "fix": fix, "exit_code": 2}
            print(json.dumps({"error": doc}, indent=2))
        super().error(message + (f"; fix: {hint}" if hint else ""))


def _vector_hint(message: str, options: Sequence[str]) -> str | None:
    """For numbers left over after a vector option (``--pose 1 -1 0.3``, ``--pose 1, -1,
    0.3``): how to write the vector. None for any other error."""
    prefix = "unrecognized arguments: "
    if not options or not message.startswith(prefix):
        return None
    tokens = re.split(r"[,\s]+", message[len(prefix) :].strip())
    try:
        numbers = [float(t) for t in tokens if t]
    except ValueError:
        return None
    if not numbers:
        return None
    return (
        f"{options[0]} takes its vector as one comma-separated value, without spaces "
        f"(e.g. {options[0]} 1.0,-1.0,0.3)"
    )


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The parser; only the command named in ``argv`` is set up (its module imported):
    the others appear in ``nfgen --help`` from the table's help lines alone."""
    from nfgen.commands import COMMANDS

    _Parser.json_output = "--json" in argv
    _Parser.vector_options = ()  # set below for the command named in argv
    parser = _Parser(
        prog="nfgen",
        description="Navigation-function control of differential-drive robots: derive, verify, "
        "generate C and CasADi, simulate.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    wanted = next((a for a in argv if not a.startswith("-")), None)
    for name, cmd in COMMANDS.items():
        p = sub.add_parser(name, help=cmd.help, description=cmd.help)
        if name == wanted:
            p.set_defaults(handler=cmd.load()(p))
            # its option strings, for as_usage_error (argparse lists them only in _actions)
            p.set_defaults(flags=frozenset(f for a in p._actions for f in a.option_strings))
            _Parser.vector_options = tuple(
                f
                for a in p._actions
                if a.metavar and "," in str(a.metavar)
                for f in a.option_strings
                if f in argv
            )
    return parser


def _terminate(signum: int, frame: object) -> None:
    # Turn SIGTERM into an exception so that temporary output is cleaned up on the way out.
    raise KeyboardInterrupt(f"signal {signum}")


_NUMBER_LIST = re.compile(r"^-[0-9.]")


def _attach_negative_values(argv: list[str]) -> list[str]:
    """Let ``--pose -2,-0.48,1.5`` through: argparse would take '-2,...' for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok.startswith("--") and "=" not in tok and i + 1 < len(argv):
            nxt = argv[i + 1]
            if _NUMBER_LIST.match(nxt):
                out.append(f"{tok}={nxt}")
                i += 2
                continue
        out.append(tok)
        i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    # While the command modules are imported, SIGINT and SIGTERM just end the process:
    # nothing is written yet, and a KeyboardInterrupt raised inside a third-party import
    # may be swallowed by it, or make the interpreter exit by SIGINT after all.
    previous = {s: signal.signal(s, signal.SIG_DFL) for s in (signal.SIGINT, signal.SIGTERM)}
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser(args)
        signal.signal(signal.SIGINT, previous[signal.SIGINT])
        signal.signal(signal.SIGTERM, _terminate)
        return _run(parser, args)
    except KeyboardInterrupt:  # outside the command, e.g. while parsing the arguments
        print("nfgen: interrupted", file=sys.stderr)
        return 130
    finally:
        # Once the command is done (e.g. while the interpreter exits), SIGTERM no longer
        # raises KeyboardInterrupt: it must not turn a finished run into a traceback.
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def entry() -> None:
    """The ``nfgen`` console script and ``python -m nfgen``: :func:`main`, then exit with
    its code. After an interrupt (130) the process leaves by ``os._exit``, so that the
    code is 130 whatever the interpreter's exit does: a CI run of
    tests/test_interrupted_generate.py ended by SIGINT (exit -2) after nfgen had caught a
    SIGTERM and printed "interrupted" (likely CPython's exit-by-SIGINT once it has seen a
    KeyboardInterrupt escape code run through its C API; not reproduced here). Everything
    is cleaned up by then; the standard streams are flushed first."""
    code = main()
    if code == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)


def _run(parser: argparse.ArgumentParser, argv: list[str]) -> int:
    args = parser.parse_args(_attach_negative_values(argv))
    try:
        return int(args.handler(args) or EXIT_OK)
    except NfgenError as err:
        if isinstance(err, ArgumentError):
            err = as_usage_error(err, getattr(args, "flags", frozenset()))
        if getattr(args, "json", False):
            print(json.dumps({"error": err.as_json()}, indent=2))
        print(f"nfgen {args.command}: {_label(err)}: {err.message}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"nfgen {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
