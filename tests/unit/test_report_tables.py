"""Every table of a report also as CSV beside it, and ``runs/index.html`` over every run folder."""
import csv
import html
import json
import re

from mb_campaigns.report import build_report
from mb_campaigns.report.index import build_index
from mb_sim.params import default_params

TABLE = re.compile(r"<table>(.*?)</table><p class=\"csv\"><a href=\"tables/([^\"]+)\">", re.S)


def cell_texts(markup):
    return [html.unescape(re.sub(r"<[^>]+>", "", c)) for c in re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", markup, re.S)]


def html_rows(markup):
    return [cell_texts(row) for row in re.findall(r"<tr[^>]*>(.*?)</tr>", markup, re.S)]


def same_cell(shown, written):
    """The HTML shows numbers to 4 significant figures, the CSV at full precision; a dash is an empty cell."""
    if shown == "\u2014":
        return written == ""
    if shown == written:
        return True
    try:
        return shown == f"{float(written):.4g}"
    except ValueError:
        # lists and dicts: each number to 4 significant figures
        parts = re.split(r"(-?\d+\.\d+(?:e[+-]\d+)?|-?\d+(?:e[+-]\d+)?)", written)
        return shown == "".join(f"{float(p):.4g}" if i % 2 else p for i, p in enumerate(parts))


def test_every_report_table_has_a_csv_equal_to_it(tmp_path):
    points = [{"speed_rpm": 3000.0, "rro_um": 54.0, "rro_x_um": 38.2, "rro_y_um": 38.2,
               "harmonics_um": {"1X": 19.1}, "harmonics_x_um": {"1X": 19.1}, "phases_x_deg": {"1X": -20.0}},
              {"speed_rpm": 6000.0, "rro_um": 42.5, "rro_x_um": 30.0, "rro_y_um": 30.0,
               "harmonics_um": {"1X": 15.0}, "harmonics_x_um": {"1X": 15.0}, "phases_x_deg": {"1X": -175.0}}]
    doc = {"campaign": "speed-sweep", "preset": "wang2005", "params": default_params(),
           "results": {"runout": {"speeds_rpm": [3000.0, 6000.0], "rro_um": [54.0, 42.5], "points": points}}}
    (tmp_path / "results.json").write_text(json.dumps(doc))
    page = build_report(tmp_path).read_text()
    tables = TABLE.findall(page)
    assert len(tables) == page.count("<table>") >= 8  # summary, values, points, Bode points, margins, modes...
    names = [name for _, name in tables]
    assert len(set(names)) == len(names)
    assert {"api_684_margins.csv", "bode_points.csv", "mode_shapes_rest.csv", "mode_shapes_rated.csv",
            "reported_values.csv", "parameters.csv"} <= set(names)
    for markup, name in tables:
        shown = html_rows(markup)
        with open(tmp_path / "tables" / name, newline="") as handle:
            written = list(csv.reader(handle))
        assert len(shown) == len(written), name
        for shown_row, written_row in zip(shown, written):
            assert len(shown_row) == len(written_row), name
            for a, b in zip(shown_row, written_row):
                assert same_cell(a, b), (name, a, b)
    assert (tmp_path / "tables" / "bode_curve.csv").is_file()
    assert {"bode.png", "mode_shapes_rest.png", "mode_shapes_rated.png"} <= set(
        re.findall(r'<img src="figures/([^"]+)"', page))


def test_index_lists_every_run_folder(tmp_path):
    params = default_params()
    runout = {"speed_rpm": 3630.0, "rro_um": 48.5, "rro_x_um": 34.3, "rro_y_um": 34.3,
              "harmonics_um": {"1X": 17.19, "2X": 0.005, "3X": 0.006}}
    runs = {"runout-20250101-120000": {"campaign": "runout", "preset": "wang2005", "started": "2025-01-01T12:00:00",
                                       "complete": True, "params": params, "dropped_samples": 0,
                                       "results": {"runout": runout}},
            "friction-20250102-090000": {"campaign": "friction", "preset": "wang2005_damper",
                                         "started": "2025-01-02T09:00:00", "complete": True, "params": params,
                                         "results": {}}}
    for name, doc in runs.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(doc))
    (tmp_path / "runout-20250101-120000" / "report.html").write_text("<html></html>")
    (tmp_path / "impulse-20250103-080000").mkdir()  # under way or killed: no results.json yet
    page = build_index(tmp_path).read_text()
    rows = html_rows(page)[1:]
    assert sorted(r[0] for r in rows) == sorted([*runs, "impulse-20250103-080000"])
    by_name = {r[0]: r for r in rows}
    assert by_name["runout-20250101-120000"][1:3] == ["runout", "wang2005"]
    assert "48.5 um pk-pk" in by_name["runout-20250101-120000"][5]
    assert by_name["friction-20250102-090000"][2] == "wang2005_damper"
    assert "no results.json" in by_name["impulse-20250103-080000"][5]
    assert 'href="runout-20250101-120000/report.html"' in page
    assert 'href="impulse-20250103-080000/"' in page
    with open(tmp_path / "index.csv", newline="") as handle:
        assert len(list(csv.reader(handle))) == 1 + 3
    # rebuilt: a new folder appears
    (tmp_path / "fan-20250104-080000").mkdir()
    assert "fan-20250104-080000" in build_index(tmp_path).read_text()
