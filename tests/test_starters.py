"""fem-hopper init: the starter cases are the repository's examples, and run."""

import tomllib

from conftest import ROOT, cli

from fem_hopper import starters

EXAMPLES = {"seed.toml": "seed.toml", "wedge2d.toml": "wedge2d.toml",
            "compare.toml": "compare_t30_mu20_phi30.toml", "sweep.toml": "sweep.toml"}


def test_each_starter_is_its_example_but_for_the_mesh_file():
    assert set(EXAMPLES) == set(starters.NAMES)
    for name, example in EXAMPLES.items():
        mine = tomllib.loads(starters.text(name))
        theirs = tomllib.loads((ROOT / "examples" / example).read_text())
        theirs.get("model", {}).pop("mesh", None)   # a starter generates its 2D mesh
        assert mine == theirs, name


def test_init_writes_the_starters_and_keeps_what_is_there(tmp_path):
    out = tmp_path / "start"
    r = cli("init", out)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(starters.NAMES)
    (out / "seed.toml").write_text("# mine\n")
    r = cli("init", out)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1
    assert "seed.toml exists" in r.stderr and (out / "seed.toml").read_text() == "# mine\n"
    r = cli("check", out / "wedge2d.toml")
    assert r.returncode == 0 and "--model 2d: runs; mesh generated" in r.stdout, r.stderr
