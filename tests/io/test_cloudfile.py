import numpy as np
import pytest

from base_placement.core.errors import FileFormatError
from base_placement.io.cloudfile import load_cloud, save_cloud


@pytest.mark.parametrize("suffix", [".ply", ".pcd", ".npy"])
def test_round_trip_keeps_non_finite_rows(tmp_path, suffix, rng):
    pts = rng.normal(size=(50, 3))
    pts[7] = np.nan
    save_cloud(pts, tmp_path / f"c{suffix}")
    back = load_cloud(tmp_path / f"c{suffix}")
    assert back.shape == (50, 3) and back.dtype == np.float64
    finite = np.isfinite(pts).all(axis=1)
    assert np.isnan(back[7]).all()
    assert np.allclose(back[finite], pts[finite])


def test_errors(tmp_path):
    with pytest.raises(FileFormatError, match="unknown extension"):
        load_cloud(tmp_path / "c.xyz")
    with pytest.raises(FileFormatError, match="not found"):
        load_cloud(tmp_path / "c.ply")
    np.save(tmp_path / "flat.npy", np.zeros((4, 2)))
    with pytest.raises(FileFormatError, match="N x 3"):
        load_cloud(tmp_path / "flat.npy")
    (tmp_path / "junk.ply").write_text("this is not a ply file\n")
    with pytest.raises(FileFormatError, match="could not be parsed"):
        load_cloud(tmp_path / "junk.ply")
    (tmp_path / "junk.npy").write_bytes(b"garbage")
    with pytest.raises(FileFormatError, match="not a readable"):
        load_cloud(tmp_path / "junk.npy")
