import numpy as np
import pytest
import yaml
from PIL import Image

from base_placement import OccupancyGrid
from base_placement.core.errors import FileFormatError, MapError
from base_placement.io.mapfile import load_map, save_map


def write_map(tmp_path, pixels, **meta):
    Image.fromarray(np.asarray(pixels, np.uint8)).save(tmp_path / "m.pgm")
    doc = {"image": "m.pgm", "resolution": 0.1, "origin": [-1.0, 2.0, 0.0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196, **meta}
    doc = {k: v for k, v in doc.items() if v is not None}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    return tmp_path / "m.yaml"


def test_trinary_values_and_row_flip(tmp_path):
    # image row 0 is the top of the map: it must become the last grid row
    pixels = [[0, 254, 205],
              [254, 254, 254]]
    g = load_map(write_map(tmp_path, pixels))
    assert g.data.tolist() == [[0, 0, 0], [100, 0, -1]]
    assert g.origin == (-1.0, 2.0) and g.resolution == 0.1


def test_negate_and_thresholds(tmp_path):
    g = load_map(write_map(tmp_path, [[0, 255, 128]], negate=1))
    assert g.data.tolist() == [[0, 100, -1]]
    g = load_map(write_map(tmp_path, [[100]], occupied_thresh=0.5, free_thresh=0.1))
    assert g.data.tolist() == [[100]]  # p = (255-100)/255 = 0.61 > 0.5


def test_png_images_are_read(tmp_path):
    Image.fromarray(np.array([[0, 254]], np.uint8)).convert("RGB").save(tmp_path / "m.png")
    path = write_map(tmp_path, [[0]], image="m.png")
    assert load_map(path).data.tolist() == [[100, 0]]


def test_round_trip(tmp_path, rng):
    data = rng.choice(np.array([0, 100, -1], np.int8), size=(23, 31))
    g = OccupancyGrid(data, 0.05, (-3.2, 1.45))
    save_map(g, tmp_path / "out" / "map.yaml")
    h = load_map(tmp_path / "out" / "map.yaml")
    assert np.array_equal(h.data, g.data)
    assert h.origin == pytest.approx(g.origin) and h.resolution == g.resolution
    assert (tmp_path / "out" / "map.pgm").read_bytes()[:2] == b"P5"


@pytest.mark.parametrize("meta, message", [
    ({"resolution": None}, "missing key.*resolution"),
    ({"image": "nope.pgm"}, "map image not found"),
    ({"origin": [0, 0]}, "origin must be"),
    ({"resolution": "fine"}, "resolution must be a number"),
    ({"free_thresh": 0.9}, "free_thresh <= occupied_thresh"),
    ({"mode": "fancy"}, "unknown mode"),
])
def test_malformed_maps(tmp_path, meta, message):
    with pytest.raises((FileFormatError, MapError), match=message):
        load_map(write_map(tmp_path, [[254]], **meta))


def test_not_yaml_and_missing_file(tmp_path):
    with pytest.raises(FileFormatError, match="not found"):
        load_map(tmp_path / "absent.yaml")
    (tmp_path / "bad.yaml").write_text("image: [unclosed")
    with pytest.raises(FileFormatError, match="not valid YAML"):
        load_map(tmp_path / "bad.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(FileFormatError, match="mapping"):
        load_map(tmp_path / "list.yaml")


def test_a_turned_map_decodes_as_map_server_places_it(tmp_path):
    """The parameters of map_server's turned test map (origin [-2, -3, -1.0], negate 1,
    thresholds 0.5 / 0.2), with an image made here: every cell lands where an independent
    decode (pixel -> turned offset from the origin) puts it."""
    rng = np.random.default_rng(7)
    pixels = rng.choice([0, 128, 255], size=(6, 9)).astype(np.uint8)
    path = write_map(tmp_path, pixels, resolution=0.1, origin=[-2.0, -3.0, -1.0], negate=1,
                     occupied_thresh=0.5, free_thresh=0.2)
    g = load_map(path)
    assert g.origin_yaw == pytest.approx(-1.0) and g.origin == (-2.0, -3.0)
    c, s = np.cos(-1.0), np.sin(-1.0)
    for r in range(6):
        for q in range(9):
            # pixel (r, q): image row 0 is the map's top; negate 1: p = value / 255
            p = pixels[r, q] / 255.0
            expected = 100 if p > 0.5 else 0 if p < 0.2 else -1
            u, v = (q + 0.5) * 0.1, (6 - 1 - r + 0.5) * 0.1
            centre = np.array([-2.0 + c * u - s * v, -3.0 + s * u + c * v])
            cell = g.world_to_cell(centre)
            assert g.data[cell[0], cell[1]] == expected
            assert g.cell_to_world(cell) == pytest.approx(centre)
    save_map(g, tmp_path / "out" / "map.yaml")
    back = load_map(tmp_path / "out" / "map.yaml")
    assert back.origin_yaw == pytest.approx(-1.0) and np.array_equal(back.blocked(), g.blocked())

