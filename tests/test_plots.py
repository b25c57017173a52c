"""`evoforage plot`: every kind writes a real picture from a smoke run's database."""

import numpy as np
import pytest
from matplotlib.image import imread

from evoforage.cli import main


@pytest.fixture(scope="module")
def smoke_db(tmp_path_factory):
    db = tmp_path_factory.mktemp("plots") / "runs.db"
    for seed in ("1", "2"):
        assert main(["evolve", "3U", "--task", "small", "--preset", "smoke", "--executor",
                     "serial", "--seed", seed, "--db", str(db), "--quiet"]) == 0
    return db


@pytest.mark.parametrize("kind", ["fitness", "cooperation", "study", "size", "tree"])
def test_plot_kinds_write_nontrivial_pngs(smoke_db, tmp_path, kind, capsys):
    out = tmp_path / f"{kind}.png"
    extra = ["--run", "1"] if kind == "tree" else []
    assert main(["plot", kind, "--db", str(smoke_db), "-o", str(out), *extra]) == 0
    assert out.stat().st_size > 10_000
    pixels = imread(out)[..., :3].reshape(-1, 3)
    colours = np.unique((pixels * 255).astype(np.uint8), axis=0)
    assert len(colours) > 20  # lines, bars, text: more than a blank canvas


def test_plot_tree_needs_one_run(smoke_db, tmp_path, capsys):
    assert main(["plot", "tree", "--db", str(smoke_db), "-o", str(tmp_path / "t.png")]) == 2
    assert "--run" in capsys.readouterr().err


def test_plot_missing_db_is_exit_2(tmp_path, capsys):
    assert main(["plot", "fitness", "--db", str(tmp_path / "none.db"), "-o", str(tmp_path / "x.png")]) == 2
