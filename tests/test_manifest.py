"""The results manifest: every published table's files exist, and `simplearm report` reads them."""

import json
from pathlib import Path

import pytest

from simplearm_gym.eval.report import load_manifest, main

MANIFEST = Path(__file__).resolve().parent.parent / "results" / "manifest.json"


def test_every_table_of_the_manifest_names_existing_files():
    tables = load_manifest(MANIFEST)
    assert {"protocol", "robomme_live"} <= set(tables)
    for name, t in tables.items():
        assert t["files"] and all(Path(f).exists() for f in t["files"]), name
        assert t["about"] and t["made_by"], name


def test_report_from_the_manifest(tmp_path):
    assert main(["--manifest", str(MANIFEST), "--table", "robomme_live", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "report.md").read_text()
    assert "RoboMME" in text and "simplearm eval --env robomme" in text


def test_a_bad_manifest_or_table_is_named(tmp_path):
    bad = tmp_path / "m.json"
    bad.write_text(json.dumps({"t": {"files": []}}))
    with pytest.raises(ValueError, match="table 't' needs 'files'"):
        load_manifest(bad)
    bad.write_text(json.dumps({"t": {"files": "x.jsonl", "report": "r"}}))
    with pytest.raises(ValueError, match="a list of paths"):
        load_manifest(bad)
    bad.write_text(json.dumps([1]))
    with pytest.raises(ValueError, match="an object of tables"):
        load_manifest(bad)
    with pytest.raises(SystemExit, match="no table nope"):
        main(["--manifest", str(MANIFEST), "--table", "nope"])
