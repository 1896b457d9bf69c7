"""The Python examples of the README and doc/ run as written."""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = ["README.md", "doc/model.md", "doc/engine.md", "doc/protocol.md"]


@pytest.mark.parametrize("doc", DOCS)
def test_examples_run(doc, tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / doc).read_text(), re.S)
    assert blocks, f"{doc} has no Python example"
    monkeypatch.chdir(tmp_path)  # examples may write files
    for code in blocks:
        exec(compile(code, f"{doc} example", "exec"), {"__name__": "__doc_example__"})


def test_the_parameter_table_is_generated_from_the_field_tables():
    """doc/parameters.md is what the C++ field tables give (regenerate: scripts/doc_parameters.py)."""
    import healdem
    import runpy

    text = runpy.run_path(str(ROOT / "scripts" / "doc_parameters.py"), run_name="doc_parameters")["text"]()
    assert (ROOT / "doc" / "parameters.md").read_text() == text
    frame = healdem.parameters.table()
    assert {"HealMat", "Wall", "Schedule", "Collider", "BackgroundDamping", "Recorder"} <= set(frame["cls"])
    assert frame.set_index(["cls", "name"]).loc[("HealMat", "phi_f"), "valid"] == "0 < phi_f < 1"
