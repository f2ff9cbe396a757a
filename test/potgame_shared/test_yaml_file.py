"""read_yaml: the one reader of users' YAML files, one-line reasons."""
import pytest

from potgame_shared.yaml_file import YamlFileError, read_yaml


def test_a_good_file_is_parsed(tmp_path):
    p = tmp_path / "ok.yaml"
    p.write_text("a: [1, 2]\n")
    assert read_yaml(p) == {"a": [1, 2]}


@pytest.mark.parametrize("content, what, detail", [
    (None, "cannot read", "No such file"),
    (b"a: \xff\xfe\n", "cannot read", "not UTF-8 text"),
    (b"a: [1, 2\n", "not valid YAML at line", "expected"),
    (b"[" * 5000, "not valid YAML", ""),
])
def test_each_failure_is_one_line_with_its_reason(tmp_path, content, what, detail):
    p = tmp_path / "bad.yaml"
    if content is not None:
        p.write_bytes(content)
    with pytest.raises(YamlFileError) as e:
        read_yaml(p)
    assert e.value.what.startswith(what) and detail in e.value.detail
    assert "\n" not in str(e.value)
