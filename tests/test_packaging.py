"""The installed package ships the paper's arm; the README and CI agree on the test command."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

import nasmc

ROOT = Path(__file__).resolve().parents[1]


def test_two_link_urdf_is_inside_the_installed_package():
    if Path(nasmc.__file__).resolve().is_relative_to(ROOT / "src"):
        pytest.skip("nasmc is imported from the source tree (editable install); CI installs it with `pip install .`")
    installed = resources.files("nasmc") / "robots" / "two_link.urdf"
    assert installed.is_file()
    assert installed.read_text() == (ROOT / "robots" / "two_link.urdf").read_text()


def test_ci_runs_the_readmes_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "README.md" in ci and "test-command" in ci
    assert "<!-- test-command -->" in readme
