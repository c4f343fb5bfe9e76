"""CSV and Markdown tables (analysis.science.tables): the reader's columns, the CSV keeps everything."""
from __future__ import annotations

import csv

import pytest

from analysis.science.tables import MD_MAX_COLUMNS, plus_minus, write_table


def test_markdown_shows_the_chosen_columns_and_the_csv_all(tmp_path):
    rows = [{f"c{i}": float(i) for i in range(14)} | {"name": "a"}]
    write_table(rows, tmp_path / "t.csv", tmp_path / "t.md", notes=["A note."], md_columns=("name", "c1", "c2"))
    with open(tmp_path / "t.csv") as fh:
        assert len(next(csv.reader(fh))) == 15
    md = (tmp_path / "t.md").read_text().splitlines()
    assert md[0] == "A note.  " and "Columns shown: 3 (15 in the CSV)" in md[1] and "`t.csv`" in md[1]
    assert md[3] == "| name | c1 | c2 |"
    with pytest.raises(ValueError, match="at most"):
        write_table(rows, None, tmp_path / "u.md", md_columns=tuple(f"c{i}" for i in range(MD_MAX_COLUMNS + 1)))


def test_markdown_rows_of_their_own(tmp_path):
    rows = [{"x_mean": 1.0, "x_resolved": 0.25}]
    write_table(rows, tmp_path / "t.csv", tmp_path / "t.md", md_rows=[{"x": plus_minus(1.0, 0.25)}])
    md = (tmp_path / "t.md").read_text()
    assert "| 1 ± 0.25 |" in md and "(2 in the CSV)" in md


def test_plus_minus_never_hides_a_missing_interval():
    assert plus_minus(1.234, 0.0567) == "1.23 ± 0.057"
    assert plus_minus(1.234, float("nan")) == "1.23 (not resolved)"
    assert plus_minus(float("nan"), 0.1) == "nan"


def test_write_table_keeps_the_old_file_when_a_row_fails(tmp_path):
    """A writer that fails half-way leaves the previous table whole and no temporary file."""
    class Broken:
        def __str__(self):
            raise RuntimeError("unprintable")

    csv_path, md_path = tmp_path / "t.csv", tmp_path / "t.md"
    write_table([{"a": 1.0}], csv_path=csv_path, md_path=md_path)
    before = csv_path.read_text(), md_path.read_text()
    with pytest.raises(RuntimeError):
        write_table([{"a": 2.0}, {"a": Broken()}], csv_path=csv_path)
    with pytest.raises(RuntimeError):
        write_table([{"a": 2.0}, {"a": Broken()}], md_path=md_path)
    assert (csv_path.read_text(), md_path.read_text()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.md"]
