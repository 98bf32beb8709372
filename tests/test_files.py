"""The record reader's parse cache (envelope.files.json_lines): what it returns is what parsing
the file afresh returns, whatever happened to the file between two reads."""

import json

from envelope.files import NOT_JSON, json_lines


def fresh(path):
    """The lines of ``path`` parsed without the cache."""
    out = []
    for line in path.read_bytes().split(b"\n"):
        if line.strip():
            try:
                out.append((line, json.loads(line.decode("utf-8"))))
            except (UnicodeDecodeError, json.JSONDecodeError):
                out.append((line, NOT_JSON))
    return out


def test_lines_are_parsed_as_json_blank_ones_left_out_bad_ones_marked(tmp_path):
    path = tmp_path / "record.jsonl"
    path.write_bytes(b'{"a": 1}\n\n  \n[1, 2]\nnot json\n\xff\xfe{}\n{"b": "x"}')
    assert json_lines(path) == fresh(path)
    assert [v for _, v in json_lines(path)] == [{"a": 1}, [1, 2], NOT_JSON, NOT_JSON, {"b": "x"}]
    assert json_lines(tmp_path / "missing.jsonl") == []


def test_appended_lines_are_parsed_and_earlier_ones_reused(tmp_path):
    path = tmp_path / "record.jsonl"
    path.write_bytes(b'{"a": 1}\n{"a": 2}\n')
    first = json_lines(path)
    with open(path, "ab") as f:
        f.write(b'{"a": 3}\n')
    again = json_lines(path)
    assert again == fresh(path)
    assert all(x[1] is y[1] for x, y in zip(first, again))  # not parsed a second time


def test_a_torn_line_is_read_as_it_is_and_again_once_completed(tmp_path):
    path = tmp_path / "record.jsonl"
    path.write_bytes(b'{"a": 1}\n{"a": ')
    assert [v for _, v in json_lines(path)] == [{"a": 1}, NOT_JSON]
    with open(path, "ab") as f:
        f.write(b'2}\n')
    assert [v for _, v in json_lines(path)] == [{"a": 1}, {"a": 2}]


def test_a_file_changed_other_than_by_appending_is_parsed_afresh(tmp_path):
    path = tmp_path / "record.jsonl"
    path.write_bytes(b'{"a": 1}\n{"a": 2}\n')
    json_lines(path)
    path.write_bytes(b'{"a": 7}\n{"a": 2}\n')  # same size, first line changed
    assert [v for _, v in json_lines(path)] == [{"a": 7}, {"a": 2}]
    path.write_bytes(b'{"a": 7}\n')  # truncated
    assert [v for _, v in json_lines(path)] == [{"a": 7}]
