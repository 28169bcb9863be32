"""Face-parsing labels: the id table, the default head's label map where its features are, label images a
scene file names and every way one is wrong."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.errors import DermisError
from dermis.images import write_png
from dermis.scene.default_head_geometry import EAR_ISLANDS, HEAD_V_EXTENT
from dermis.scene.face_labels import ABSENT_ON_DEFAULT_HEAD, LABELS, default_head_label_map, read_label_map
from dermis.scene.scene import load_scene

SIZE = 256  # the regions are placed in metres: a small map has the same layout
OBJ_QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n"


@pytest.fixture(scope="module")
def ids():
    return default_head_label_map(SIZE)[..., 0]


@pytest.fixture(scope="module")
def head():
    from dermis.scene.default_head import default_head
    from dermis.scene.default_head_landmarks import default_head_landmarks

    return default_head()[0], {lm.name: lm for lm in default_head_landmarks()}


def label_at(ids, mesh, landmark, radius: int = 0) -> set[str]:
    """The labels of the texels within ``radius`` of the one under ``landmark``."""
    uv = np.einsum("k,kd->d", landmark.barycentric, mesh.uvs[mesh.indices[landmark.triangle]].astype(np.float64))
    row, col = int(uv[1] * ids.shape[0]), int(uv[0] * ids.shape[1])
    window = ids[max(row - radius, 0): row + radius + 1, max(col - radius, 0): col + radius + 1]
    return {LABELS[i] for i in np.unique(window)}


def test_the_table_begins_as_the_face_parsing_datasets_do():
    assert LABELS[:8] == ("background", "skin", "nose", "eyes", "brows", "lips", "ears", "neck")
    assert len(set(LABELS)) == len(LABELS) and set(ABSENT_ON_DEFAULT_HEAD) <= set(LABELS)


def test_the_default_head_has_every_label_but_hair(ids):
    assert ids.dtype == np.uint8
    present = {LABELS[i] for i in np.unique(ids)}
    assert present == set(LABELS) - set(ABSENT_ON_DEFAULT_HEAD)
    assert default_head_label_map(SIZE).shape == (SIZE, SIZE, 1)


def test_background_lies_only_between_the_islands(ids):
    rows = (np.arange(SIZE) + 0.5) / SIZE
    cols = (np.arange(SIZE) + 0.5) / SIZE
    head = rows < HEAD_V_EXTENT
    assert (ids[head] != 0).all()  # the head's island is skin where no other region is
    for u0, v0, u1, v1 in EAR_ISLANDS.values():
        inside = ids[np.ix_((rows > v0) & (rows < v1), (cols > u0) & (cols < u1))]
        assert (inside == LABELS.index("ears")).all()
    assert (ids[~head] == 0).any()  # the gutters round the ear islands


def test_the_labels_lie_under_the_features_landmarks(ids, head):
    mesh, at = head
    assert label_at(ids, mesh, at["nose_tip"]) == {"nose"}
    assert label_at(ids, mesh, at["lips_meeting_middle"], 1) & {"lips", "mouth"} == {"lips", "mouth"}
    for side in ("left", "right"):
        assert "lips" in label_at(ids, mesh, at[f"{side}_mouth_corner"], 2)
        assert label_at(ids, mesh, at[f"{side}_upper_lid_middle"]) == {"eyes"}
        assert label_at(ids, mesh, at[f"{side}_brow_middle"]) == {"brows"}
        assert label_at(ids, mesh, at[f"{side}_ear_top"]) == {"ears"}
        assert "neck" in label_at(ids, mesh, at[f"{side}_jaw_angle"], 3)  # the neck begins at the jaw
    assert label_at(ids, mesh, at["glabella"]) == {"skin"}
    assert label_at(ids, mesh, at["chin_front"]) == {"skin"}


def test_the_neck_is_the_head_below_the_jaw(ids, head):
    mesh, _ = head
    uv = mesh.uvs.astype(np.float64)
    texel = ids[np.minimum((uv[:, 1] * SIZE).astype(int), SIZE - 1), np.minimum((uv[:, 0] * SIZE).astype(int), SIZE - 1)]
    on_head, y = uv[:, 1] < HEAD_V_EXTENT - 1.0 / SIZE, mesh.positions[:, 1]
    neck = LABELS.index("neck")
    assert (texel[on_head & (y < -0.13)] == neck).all()
    assert (texel[on_head & (y > -0.07)] != neck).all()


def test_the_map_is_kept_in_the_disk_cache():
    from dermis.disk_cache import entry_path

    first = default_head_label_map(64)
    assert entry_path("default-head-labels", {"size": 64}).is_file()
    assert np.array_equal(default_head_label_map(64), first)
    with pytest.raises(ValueError):
        default_head_label_map(8)


# --- label images ---


def _png(tmp_path, data, name="labels.png"):
    from PIL import Image

    path = tmp_path / name
    data = np.asarray(data)
    if data.dtype == np.uint16:  # write_png makes 8-bit files
        Image.fromarray(data[..., 0]).save(path)
    else:
        write_png(path, data)
    return path


def test_a_label_image_grey_or_grey_rgb(tmp_path):
    ids = np.arange(16, dtype=np.uint8).reshape(4, 4) % len(LABELS)
    grey = read_label_map(_png(tmp_path, ids[..., None], "grey.png"))
    rgb = read_label_map(_png(tmp_path, np.repeat(ids[..., None], 3, axis=2), "rgb.png"))
    assert grey.kind == "labels" and grey.color_space == "linear" and grey.data.shape == (4, 4, 1)
    assert np.array_equal(grey.data[..., 0], ids) and np.array_equal(rgb.data, grey.data)


@pytest.mark.parametrize("data, match", [
    (np.full((4, 4, 1), len(LABELS), np.uint8), f"label id {len(LABELS)} is not one of the {len(LABELS)} labels"),
    (np.full((4, 4, 1), 3, np.uint16), "the labels image is 16-bit"),
    (np.stack([np.full((4, 4), 1), np.full((4, 4), 2), np.full((4, 4), 1)], axis=2).astype(np.uint8), "in colour"),
])
def test_a_bad_label_image_is_one_line(tmp_path, data, match):
    path = _png(tmp_path, data)
    with pytest.raises(DermisError, match=match) as info:
        read_label_map(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_a_scene_file_with_landmarks_and_labels_loads_both(tmp_path):
    from dermis.scene.landmarks import Landmark, write_landmarks

    (tmp_path / "quad.obj").write_text(OBJ_QUAD)
    write_landmarks(tmp_path / "lm.json", [Landmark("corner", 1, (0.0, 1.0, 0.0))])
    _png(tmp_path, np.full((8, 8, 1), LABELS.index("skin"), np.uint8), "head-labels.png")
    (tmp_path / "scene.toml").write_text("mesh = 'quad.obj'\nunits_per_meter = 1\nlandmarks = 'lm.json'\n"
                                         "labels = 'head-labels.png'\n")
    scene = load_scene(tmp_path / "scene.toml")
    assert [lm.name for lm in scene.landmarks] == ["corner"]
    assert scene.labels.kind == "labels" and (scene.labels.data == LABELS.index("skin")).all()
    assert "labels" not in scene.maps  # read on the CPU only, never a texture


def test_a_scene_files_bad_labels_are_one_line(tmp_path):
    (tmp_path / "quad.obj").write_text(OBJ_QUAD)
    _png(tmp_path, np.full((8, 8, 1), 200, np.uint8), "big.png")
    (tmp_path / "big.toml").write_text("mesh = 'quad.obj'\nlabels = 'big.png'\n")
    with pytest.raises(DermisError, match=r"big.png: label id 200 is not one of"):
        load_scene(tmp_path / "big.toml")
    (tmp_path / "none.toml").write_text("mesh = 'quad.obj'\nlabels = 'none.png'\n")
    with pytest.raises(DermisError, match=r"none.png: image file not found"):
        load_scene(tmp_path / "none.toml")
    inside = tmp_path / "inside"
    inside.mkdir()
    (inside / "quad.obj").write_text(OBJ_QUAD)
    (inside / "out.toml").write_text("mesh = 'quad.obj'\nlabels = '../big.png'\n")
    with pytest.raises(DermisError, match="out.toml: labels: .* outside the confining folder"):
        load_scene(inside / "out.toml", confine=inside)


def test_the_default_head_scene_carries_its_labels_and_landmarks():
    from dermis.scene.default_head_landmarks import default_head_landmarks

    scene = load_scene(None)
    assert scene.landmarks == default_head_landmarks()
    assert scene.labels.data.shape == (512, 512, 1) and scene.labels.data.dtype == np.uint8
    assert np.array_equal(scene.labels.data, default_head_label_map(512))
