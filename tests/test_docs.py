"""The user guide and API reference build with Sphinx, warnings as errors.

What a newcomer reads must not rot silently: a docstring that stops parsing, a
module missing from docs/api.rst or a broken toctree fails here.
"""

import pkgutil
import subprocess
import sys

import pytest
from conftest import ROOT

import fem_hopper


def test_every_module_is_in_the_api_reference():
    api = (ROOT / "docs" / "api.rst").read_text()
    mods = [m.name for m in pkgutil.walk_packages(fem_hopper.__path__, "fem_hopper.")
            if not m.name.endswith("__main__")]
    missing = [m for m in mods if f".. automodule:: {m}\n" not in api]
    assert not missing, f"add to docs/api.rst: {missing}"


def test_the_docs_build_with_warnings_as_errors(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_parser")
    r = subprocess.run([sys.executable, "-m", "sphinx", "-E", "-W", "--keep-going", "-q",
                        "-b", "html", str(ROOT / "docs"), str(tmp_path / "html")],
                       capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stderr[-3000:]
    assert (tmp_path / "html" / "api.html").stat().st_size > 100_000
    assert (tmp_path / "html" / "models.html").exists()
