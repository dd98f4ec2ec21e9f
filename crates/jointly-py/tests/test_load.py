"""Loading: shipped names, model files, URDFs, and LoadError's attributes."""

from pathlib import Path

import pytest

import jointly

URDF = """<robot name="planar">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2_tip" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="1 0 0"/></joint>
</robot>
"""


def test_every_shipped_model_loads():
    names = jointly.shipped()
    assert "harmony" in names and "panda" in names
    for name in names:
        m = jointly.load(name)
        assert m.dof > 0 and m.home.shape == (m.dof,)
        assert m.source.endswith("(shipped)")


def test_urdf_needs_a_tip_and_loads_with_one(tmp_path):
    path = tmp_path / "planar.urdf"
    path.write_text(URDF)
    with pytest.raises(jointly.LoadError) as e:
        jointly.load(str(path))
    assert e.value.file == str(path) and "tip" in str(e.value)
    m = jointly.load(path, tip="tip")  # a pathlib.Path works too
    assert m.joints == ["j1", "j2"]
    p, _ = m.fk([0.0, 0.0])
    assert abs(p[0] - 2.0) < 1e-12


def test_model_file_error_has_file_line_and_item(tmp_path):
    (tmp_path / "planar.urdf").write_text(URDF)
    toml = tmp_path / "planar.toml"
    toml.write_text(
        'name = "planar"\n'
        'urdf = "planar.urdf"\n'
        'tip = "tip"\n'
        "\n"
        "[[constraint]]\n"
        'kind = "mirror"\n'
        'joint = "j9"\n'
        'of = "j1"\n'
    )
    with pytest.raises(jointly.LoadError) as e:
        jointly.load(toml)
    err = e.value
    assert err.file == str(toml)
    assert err.line == 7
    assert err.item == "j9"
    assert "j1" in err.closest  # the closest known joint names
    assert str(err).startswith(f"{toml}:7:")


def test_unknown_name_lists_the_shipped_models():
    with pytest.raises(jointly.LoadError) as e:
        jointly.load("no-such-robot")
    assert e.value.item == "no-such-robot" and e.value.line is None
    assert "harmony" in str(e.value)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(jointly.LoadError) as e:
        jointly.load(str(tmp_path / "missing.toml"))
    assert "not found" in str(e.value)
    with pytest.raises(jointly.LoadError):
        jointly.load(str(tmp_path))


def test_options_are_checked():
    with pytest.raises(ValueError, match="mimic"):
        jointly.load("harmony", mimic="sometimes")
    with pytest.raises(ValueError, match="task"):
        jointly.load("harmony", task="dance")
    with pytest.raises(TypeError, match="spec"):
        jointly.load(42)
    pose = jointly.load("harmony", task="pose")
    assert [t["kind"] for t in pose.tasks] == ["pose"]


def test_load_error_is_an_exception_with_attributes():
    assert issubclass(jointly.LoadError, Exception)
    with pytest.raises(jointly.LoadError) as e:
        jointly.load("")
    assert hasattr(e.value, "file") and hasattr(e.value, "line") and hasattr(e.value, "item")
