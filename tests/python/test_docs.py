"""The Python examples of the README and doc/ run as written."""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = ["README.md", "doc/model.md", "doc/engine.md"]


@pytest.mark.parametrize("doc", DOCS)
def test_examples_run(doc, tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / doc).read_text(), re.S)
    assert blocks, f"{doc} has no Python example"
    monkeypatch.chdir(tmp_path)  # examples may write files
    for code in blocks:
        exec(compile(code, f"{doc} example", "exec"), {"__name__": "__doc_example__"})
