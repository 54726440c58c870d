import sys

import pytest

from base_placement.cli.main import main
from base_placement.gesture.landmarks import HandDetector, MissingDependencyError


def test_without_mediapipe_first_use_names_what_to_install(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "mediapipe", None)  # import mediapipe -> ImportError
    with pytest.raises(MissingDependencyError, match=r"pip install 'mediapipe==0\.10\.21'"):
        HandDetector()
    from PIL import Image

    img = tmp_path / "x.png"
    Image.new("RGB", (32, 32)).save(img)
    assert main(["gesture", "--image", str(img)]) == 2
    err = capsys.readouterr().err
    assert "mediapipe==0.10.21" in err and err.strip().count("\n") == 0
