import pytest

from base_placement.core.errors import FileFormatError
from base_placement.io import validate as files


def test_read_text(tmp_path):
    (tmp_path / "a.yaml").write_bytes(b"\xef\xbb\xbfkey: 1\n")
    assert files.read_text(tmp_path / "a.yaml", "map file") == "key: 1\n"
    (tmp_path / "m.pgm").write_bytes(b"P5\n2 2\n255\n\xff\x00\xcd\x00")
    with pytest.raises(FileFormatError, match=r"map file .*m.pgm is not UTF-8 text: byte 0xff .*image or binary"):
        files.read_text(tmp_path / "m.pgm", "map file")
    with pytest.raises(FileFormatError, match="is a directory"):
        files.read_text(tmp_path, "map file")
    with pytest.raises(FileFormatError, match="map file not found"):
        files.read_text(tmp_path / "none.yaml", "map file")
    (tmp_path / "big.yaml").write_bytes(b"#" * 100)
    with pytest.raises(FileFormatError, match="at most 10 bytes"):
        files.read_text(tmp_path / "big.yaml", "config file", max_bytes=10)


def test_yaml_mappings(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("a: 5e-1\nb: 1E3\nc: yes\nd: '5e-1'\n")
    assert files.load_yaml_mapping(path, "config file") == {"a": 0.5, "b": 1000.0, "c": True, "d": "5e-1"}
    for text, message in (("- a\n", "must hold a YAML mapping"), ("1: 2\n", "keys must be text"),
                          ("a: [\n", "not valid YAML"), ("", "got nothing")):
        path.write_text(text)
        with pytest.raises(FileFormatError, match=message):
            files.load_yaml_mapping(path, "config file")
    assert files.load_yaml_mapping(path, "config file", empty_ok=True) == {}


def test_output_paths_are_checked_without_creating_anything(tmp_path):
    with pytest.raises(FileFormatError, match="--figure .* is a directory"):
        files.output_file(tmp_path, "--figure", files.FIGURE_SUFFIXES)
    with pytest.raises(FileFormatError, match="must end in .png"):
        files.output_file(tmp_path / "f.txt", "--figure", files.FIGURE_SUFFIXES)
    (tmp_path / "file").write_text("x")
    with pytest.raises(FileFormatError, match="is not a directory"):
        files.output_file(tmp_path / "file" / "f.png", "--figure")
    with pytest.raises(FileFormatError, match="exists and is not a directory"):
        files.output_dir(tmp_path / "file", "--out")
    assert files.output_dir(tmp_path / "a" / "b", "--out") == tmp_path / "a" / "b"
    assert files.output_file(tmp_path / "c" / "f.png", "--figure") == tmp_path / "c" / "f.png"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
