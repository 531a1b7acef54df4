"""The code blocks of the README and of the documentation run as tests (Sybil).

* ```` ```python ```` blocks run in order, one namespace per page, in a
  temporary folder (an example never writes into the repository).
* ```` ```bash ```` blocks run line by line in the same folder, with `endoik`
  on the PATH and the repository's `tests/` and `examples/` beside it. Each
  line must end with the exit code its comment states (``exit code 1``,
  ``exit 0``), else 0.
* ```` ```{.bash .long} ```` blocks are run by ``make docs`` (``ENDOIK_LONG_EXAMPLES=1``),
  not by ``make test``. ```` ```{.bash .skip} ```` blocks (set-up, benchmarks and
  cluster commands) are not run here: ``make`` and CI run them.
* ```` ```console ```` blocks are sessions: each ``$ command`` runs like a
  ``bash`` line, and the lines after it are its output (stdout, then stderr),
  compared line by line.
* ```` ```toml ```` blocks are read as what they show: a scene (it has
  ``start``), a mobile manipulator (it has ``[arm]``), else a system file.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import pytest
from sybil import Sybil
from sybil.parsers.markdown import CodeBlockParser, PythonCodeBlockParser

ROOT = Path(__file__).resolve().parent
LINKED = ("tests", "examples")
"""Folders of the repository that the examples read, linked into their folder."""

COMMAND_SECONDS = 600
"""Most time one command line of an example may take."""


def _setup(namespace):
    folder = Path(tempfile.mkdtemp(prefix="endoik-example-"))
    for name in LINKED:
        (folder / name).symlink_to(ROOT / name)
    (folder / "docs" / "img").mkdir(parents=True)
    namespace["__example_folder__"] = folder
    namespace["__previous_cwd__"] = os.getcwd()
    os.chdir(folder)


def _teardown(namespace):
    os.chdir(namespace["__previous_cwd__"])


def _commands(source: str):
    """The command lines of a block (continuations joined, comments kept for the exit code)."""
    for line in source.replace("\\\n", " ").splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            yield line


def _expected_code(line: str) -> int:
    comment = line.split(" #", 1)[1] if " #" in line else ""
    found = re.search(r"exit(?: code)? (\d+)", comment)
    return int(found.group(1)) if found else 0


def _run(example, command: str):
    """Run one command line in the example's folder, ``endoik`` on the PATH."""
    path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"
    return subprocess.run(
        ["bash", "-c", command],
        cwd=example.namespace["__example_folder__"],
        env=dict(os.environ, PATH=path),
        capture_output=True,
        text=True,
        timeout=COMMAND_SECONDS,
    )


def _run_shell(example, long: bool = False):
    if long and os.environ.get("ENDOIK_LONG_EXAMPLES") != "1":
        pytest.skip("a long example: make docs runs it")
    for line in _commands(example.parsed):
        command = line.split(" #", 1)[0].strip()
        done = _run(example, command)
        expected = _expected_code(line)
        if done.returncode != expected:
            raise AssertionError(
                f"{shlex.quote(command)} ended with exit code {done.returncode}, "
                f"the text says {expected}:\n{done.stderr[-2000:]}"
            )


def _run_session(example):
    sessions, current = [], None
    for line in example.parsed.splitlines():
        if line.startswith("$ "):
            current = (line[2:], [])
            sessions.append(current)
        elif current is not None:
            current[1].append(line.rstrip())
    for command, expected in sessions:
        done = _run(example, command)
        got = [line.rstrip() for line in (done.stdout + done.stderr).splitlines()]
        while expected and not expected[-1]:
            expected.pop()
        assert got == expected, (
            f"$ {command}\nexpected:\n" + "\n".join(expected) + ("\ngot:\n" + "\n".join(got))
        )


def _read_toml(example):
    data = tomllib.loads(example.parsed)
    if "start" in data:
        from endoik.planning import Scene

        Scene.from_dict(data, "example")
    elif "arm" in data:  # a mobile manipulator: its platform a built-in
        from endoik.robots import registry
        from endoik.robots.manipulator_files import manipulator_from_dict

        manipulator_from_dict(data, "example", Path("."), "example", registry.resolve)
    else:
        from endoik.robots.sysfile import system_from_dict

        system_from_dict(data, "example")


class _Long(CodeBlockParser):
    def evaluate(self, example):
        return _run_shell(example, long=True)


_docs = Sybil(
    parsers=[
        PythonCodeBlockParser(),
        CodeBlockParser("bash", _run_shell),
        _Long("{.bash .long}"),
        CodeBlockParser("console", _run_session),
        CodeBlockParser("toml", _read_toml),
    ],
    patterns=["README.md", "docs/*.md", "docs/guides/*.md"],
    setup=_setup,
    teardown=_teardown,
)


pytest_collect_file = _docs.pytest()
