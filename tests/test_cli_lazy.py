"""Commands load lazily: ``--help`` lists them from :data:`missionplan.cli.app.COMMANDS` without importing them,
and ``build`` imports only the stacks it uses."""

from __future__ import annotations

import importlib
import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from missionplan.cli import app
from missionplan.cli.app import COMMANDS

ROOT = Path(__file__).resolve().parents[1]

# Imports a fresh interpreter made, printed one a line after the command ran (SystemExit caught).
_RUN = r"""
import os, sys
from missionplan.cli import main
sys.argv = ["missionplan", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
modules = "\n".join(sorted(sys.modules))
if os.environ.get("MODULES_TO"):  # a file, so that stdout and stderr are the command's own
    open(os.environ["MODULES_TO"], "w").write(modules)
else:
    sys.stderr.write(modules)
"""


def _modules_after(*args) -> set:
    out = subprocess.run([sys.executable, "-c", _RUN, *args], capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return set(out.stderr.split())


def _registered(name: str):
    importlib.import_module(f"missionplan.cli.{COMMANDS[name].module}")
    for info in app.registered_commands:
        if (info.name or info.callback.__name__) == name:
            return info
    raise AssertionError(f"{name} not registered")


@pytest.mark.parametrize("name", list(COMMANDS))
def test_the_summary_is_the_first_paragraph_of_the_commands_help(name):
    info = _registered(name)
    doc = inspect.getdoc(info.callback).split("\n\n")[0].replace("\n", " ")
    assert COMMANDS[name].summary == doc
    panel = info.rich_help_panel
    assert COMMANDS[name].panel == getattr(panel, "value", panel)  # typer's DefaultPlaceholder when unset


def test_help_imports_no_command_and_no_heavy_stack():
    mods = _modules_after("--help")
    assert not {f"missionplan.cli.{c.module}" for c in COMMANDS.values()} & mods
    heavy = {"numpy", "scipy", "numba", "plotly", "matplotlib", "mavsdk", "pyvrp", "fcl", "trimesh",
             "missionplan.planning", "missionplan.scene"}
    assert not heavy & mods, heavy & mods


def test_a_command_imports_its_own_module_only():
    mods = _modules_after("check", "--help")
    assert "missionplan.cli.check" in mods
    assert not {"missionplan.cli.build", "missionplan.cli.fly", "missionplan.cli.show"} & mods


def test_the_listing_is_the_same_with_every_command_loaded():
    lazy = subprocess.run([sys.executable, "-m", "missionplan", "--help"], capture_output=True, text=True,
                          check=True, env=dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="100")).stdout
    for name in COMMANDS:
        _registered(name)
    loaded = CliRunner().invoke(app, ["--help"], env={"COLUMNS": "100"}, prog_name="python -m missionplan")
    assert loaded.exit_code == 0
    assert loaded.stdout.split() == lazy.split()
    assert "build" in lazy and "Inspect" in lazy


def test_an_unknown_command_is_one_line_exit_2():
    r = CliRunner().invoke(app, ["bogus"])
    assert r.exit_code == 2
    assert "No such command" in r.output


# The tiny scene with its block given as halfspaces: the build runs both kinds of LP (the polytope's
# Chebyshev centre and boundedness, the tour bound's subtour LP).
_HALFSPACE_BLOCK = """
    halfspaces:
      A: [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]
      b: [2.0, 0.0, 2.0, 0.0, 3.0, 0.0]
"""

# Stacks ``build`` must not import: scipy.optimize (HiGHS comes from highspy) and the optional/heavy ones.
_NOT_IN_BUILD = {"scipy.optimize", "plotly", "matplotlib", "mavsdk", "numba", "pyvrp", "trimesh", "coacd", "dask"}


def test_build_imports_no_stack_it_does_not_use_and_highs_prints_nothing(tmp_path):
    text = (ROOT / "tests" / "data" / "scenes" / "tiny.yaml").read_text()
    box = "    box: {min: [0.0, 0.0, 0.0], max: [2.0, 2.0, 3.0]}\n"
    assert box in text
    scene = tmp_path / "halfspace.yaml"
    scene.write_text(text.replace(box, _HALFSPACE_BLOCK.lstrip("\n")))
    listing = tmp_path / "modules.txt"
    out = subprocess.run([sys.executable, "-c", _RUN, "build", str(scene), "-o", str(tmp_path / "t.plan"), "--quiet",
                          "--json"], capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT), MODULES_TO=str(listing)))
    report = json.loads(out.stdout)  # stdout is one JSON object: no HiGHS banner or log in it
    assert out.stderr == ""
    assert report["lower_bound"] > 0 and report["bound_method"].startswith("held-karp")
    mods = set(listing.read_text().split())
    assert {"missionplan.cli.build", "missionplan.geometry.polytope", "missionplan.planning.subtour"} <= mods
    assert not _NOT_IN_BUILD & mods, _NOT_IN_BUILD & mods
