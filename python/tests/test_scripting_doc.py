"""Every Python block of docs/scripting.md runs, in order, in one namespace,
against the granserve of conftest.py (its address replaces the doc's), in a
scratch directory for the files the blocks write."""

import pathlib
import re

DOC = pathlib.Path(__file__).resolve().parents[2] / "docs" / "scripting.md"


def test_every_python_block_of_the_scripting_page_runs(server, tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.S)
    assert len(blocks) >= 6
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for k, block in enumerate(blocks):
        code = block.replace("http://127.0.0.1:8080", server.url)
        exec(compile(code, f"{DOC.name}, python block {k + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "finished 2000 samples" in out
    assert "400 config.drive.frequency" in out  # the error block printed the field
    assert (tmp_path / "panels4-C.png").stat().st_size > 0
