"""The report page of a reproduction (``sandspin.report``), its claim table (``sandspin.verdicts``), and the page
in a real browser.

One small, fast reproduction (coarse grids, few tilts and rates) is made once for the session (tests/
test_faults_report.py reads it too); the tests read it or copies of it. The browser test drives Debian's
headless Chromium through Selenium (marker ``browser``).
"""

import contextlib
import json
import os
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

from sandspin import verdicts
from sandspin.cli import main
from sandspin.report import build, load
from small_reproduction import reproduce_small

pytestmark = pytest.mark.slow


_MADE = {}


def small_reproduction(tmp_path_factory):
    """The small reproduction, made on the first call of a session (it takes most of a minute) and shared:
    tests that change it change a copy."""
    if "folder" not in _MADE:
        out = tmp_path_factory.mktemp("reproduction")
        reproduce_small(out)
        _MADE["folder"] = out
    return _MADE["folder"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return small_reproduction(tmp_path_factory)


class _Links(HTMLParser):
    """The ``src`` of every image and the ``href`` of every link, and the claim rows, of a page."""

    def __init__(self):
        super().__init__()
        self.images, self.links, self.rows, self.verdicts = [], [], [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs["src"])
        if tag == "a":
            self.links.append(attrs["href"])
        if tag == "tr" and attrs.get("id", "").startswith("claim-"):
            self.rows.append(int(attrs["id"].removeprefix("claim-")))
        if tag == "span" and "verdict" in attrs.get("class", ""):
            self.verdicts.append(attrs["class"].split()[-1])


def _parse(path):
    parser = _Links()
    parser.feed(Path(path).read_text())
    return parser


def test_the_page_shows_every_figure_and_one_row_per_claim_with_a_verdict(folder):
    page = _parse(folder / "index.html")
    judged = verdicts.rows(load(folder))
    construction = [r.number for r in judged if r.by_construction]
    # The rows that hold by construction come last, in a table of their own (they are not counted as agreement).
    assert page.rows == [r.number for r in judged if r.number not in construction] + construction
    classes = {v.replace(" ", "-") for v in verdicts.VERDICTS}  # a verdict's CSS class
    assert len(page.verdicts) == sum(len(r.judged) for r in judged) and set(page.verdicts) <= classes
    summary = json.loads((folder / "summary.json").read_text())
    for name, figure in summary["figures"].items():
        assert f"{name}.png" in page.images
        for path in figure["paths"].values():
            assert os.path.basename(path) in page.links  # PDF, CSV, NetCDF too
    assert "figure1_rotation.gif" in page.images
    local = [x for x in page.images + page.links if not x.startswith("#")]
    assert all((folder / x).is_file() for x in local)  # works from file://, nothing from the network
    text = (folder / "index.html").read_text()
    assert "http://" not in text and "https://" not in text and "<script" not in text
    assert summary["provenance"]["git_commit"] is None or summary["provenance"]["git_commit"][:7] in text
    assert all(part in text for part in summary["provenance"]["wall_s"])


def test_report_rebuilds_the_same_page_without_running_anything(folder, tmp_path, capsys):
    copy = shutil.copytree(folder, tmp_path / "copy")
    os.remove(copy / "index.html")
    assert main(["report", str(copy), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["claims"] == len(verdicts.CLAIMS) and out["size_bytes"] == os.path.getsize(copy / "index.html")
    assert (copy / "index.html").read_text() == (folder / "index.html").read_text()


def test_the_page_and_the_markdown_come_from_one_source(folder, tmp_path):
    """A number changed in claims.json changes the page's table and the Markdown's, and the verdict with it."""
    copy = shutil.copytree(folder, tmp_path / "copy")
    claims = json.loads((copy / "claims.json").read_text())
    ratio = claims["silica_gel_vs_sand"]
    before = f"ratio {ratio['ratio']:.2f}"
    ratio["r_k_cm"]["silica-gel"] = 0.8 * ratio["r_k_cm"]["sand"]  # as the paper measured
    ratio["ratio"] = 0.8
    (copy / "claims.json").write_text(json.dumps(claims))
    markdown = tmp_path / "reproduction.md"
    build(copy, markdown=markdown)
    for text in ((copy / "index.html").read_text(), markdown.read_text(), (copy / "reproduction.md").read_text()):
        assert "ratio 0.80" in text and before not in text
    row = next(r for r in verdicts.rows(load(copy)) if r.number == 15)
    assert row.diameter.verdict == "agrees"
    line = next(x for x in markdown.read_text().splitlines() if x.startswith("| 15 |"))
    cells = re.split(r"(?<!\\)\|", line)  # a cell's own | is escaped
    assert "; agrees: " in cells[4]  # the diameter's column


@pytest.mark.parametrize("excess, verdict", [(0.0, "agrees"), (0.999, "agrees"), (1.001, "finding"), (-1.5, "finding")])
def test_a_verdict_follows_its_rule(folder, excess, verdict):
    """Claim 5's rule, |R_k − 1.2| ≤ 0.05 + ΔR (the paper's last digit and the grid spacing), read from Figure 5's
    numbers; ``excess`` is the distance from 1.2 in units of that tolerance."""
    numbers = load(folder)
    tol = 0.05 + numbers.dR
    numbers.figure("figure5")["R_k"]["tilt"] = 1.2 + excess * tol
    row = next(r for r in verdicts.rows(numbers) if r.number == 5)
    assert row.diameter.verdict == verdict and "1.2 ± " in row.diameter.why and row.surface is None


@pytest.mark.parametrize(
    "change, verdict",
    [
        ({}, None),
        ({"contrast": 10.5, "share": 0.51}, "agrees"),
        ({"contrast": 9.5, "share": 0.9}, "finding"),
        ({"contrast": 100.0, "share": 0.5}, "finding"),
    ],
)
def test_the_whirlpool_is_judged_on_the_tracers_swirl_and_how_many_move(folder, change, verdict):
    """Claim 20: the rms swirl inside over ten times that outside, and over half the tracers inside moving."""
    numbers = load(folder)
    s = numbers.figure("surface_paths")
    if change:
        s["swirl_rms_rad_s"] = {"inside": change["contrast"] * 0.01, "outside": 0.01}
        s["bands"]["inside"] |= {"grains": 10, "moving_share": change["share"]}
    row = next(r for r in verdicts.rows(numbers) if r.number == 20)
    assert row.diameter is None and row.surface.verdict in ({"agrees", "finding"} if verdict is None else {verdict})
    assert "rms inside the kink" in row.surface.ours and "1/layer" in row.surface.why


@pytest.mark.parametrize("drift, verdict", [(0.99, "agrees"), (1.01, "finding")])
def test_the_paths_just_inside_the_kink_are_judged_on_their_drift(folder, drift, verdict):
    """Claim 29: a median azimuthal drift under one grid cell a rotation, for the tracers just inside the kink."""
    numbers = load(folder)
    s = numbers.figure("surface_paths")
    s["bands"]["just inside"] |= {"grains": 5, "drift_d_per_rotation": drift, "radial_span_d": 0.5}
    row = next(r for r in verdicts.rows(numbers) if r.number == 29)
    assert row.surface.verdict == verdict and f"drift {drift:.2g} cells" in row.surface.ours


BEAKER_CLAIMS = {
    12: "omega_up",
    13: "omega_down",
    14: "path_independence",
    15: "silica_gel_vs_sand",
    16: "container_independence",
    17: "alpha_jump",
    18: "silica_gel_vs_sand",
    23: "alpha_jump_down",
}


@pytest.mark.parametrize("number, key", BEAKER_CLAIMS.items())
def test_a_beaker_row_says_how_long_its_runs_turned_and_is_open_on_an_unsettled_run(folder, number, key):
    """Each beaker claim, on both models, says how many rotations its runs turned to steady (claims.json's
    "settling"); a run that reached its cap unsettled makes a counted verdict open, and leaves the others as
    they were."""
    numbers = load(folder)
    for model, claims in (("diameter", numbers.claims), ("surface", numbers.claims["surface"])):
        s = claims[key]["settling"]
        assert s["segments"] >= 1 and s["not_steady"] == 0, (model, s)
        before = getattr(next(r for r in verdicts.rows(numbers) if r.number == number), model)
        lo, hi = s["rotations"]
        assert f"{lo if lo == hi else f'{lo}–{hi}'} rotations each, all steady" in before.ours
        s["not_steady"] = 1
        after = getattr(next(r for r in verdicts.rows(numbers) if r.number == number), model)
        assert "1 not steady at the cap" in after.ours
        if before.verdict in verdicts.COUNTED:
            assert after.verdict == "open" and f"else: {before.verdict}" in after.why
        else:
            assert after[1:3] == before[1:3]
        s["not_steady"] = 0


def test_each_rule_is_judged_again_at_the_ends_of_theta_f(folder):
    """The θ_f ± 1° column reads the numbers measured there: a change at one end shows at that end alone."""
    numbers = load(folder)
    assert numbers.shifts() == ["-1", "+1"]
    at = numbers.claims["theta_f_range"]
    assert [at[k]["theta_f"] for k in ("-1", "+1")] == [numbers.theta_f - 1, numbers.theta_f + 1]
    at["-1"]["figure5"]["R_k"]["tilt"] = 1.2
    at["+1"]["figure5"]["R_k"]["tilt"] = 0.5
    row = next(r for r in verdicts.rows(numbers) if r.number == 5).diameter
    assert row.theta_range == f"agrees at {numbers.theta_f - 1:g}°; finding at {numbers.theta_f + 1:g}°"
    at["+1"]["figure5"]["R_k"]["tilt"] = numbers.figure("figure5")["R_k"]["tilt"] = 1.2
    row = next(r for r in verdicts.rows(numbers) if r.number == 5).diameter
    assert row.verdict == "agrees"
    assert row.theta_range == f"holds at {numbers.theta_f - 1:g}° and {numbers.theta_f + 1:g}°"
    by_construction = [r for r in verdicts.rows(numbers) if r.by_construction]
    assert by_construction and all(j.theta_range == "" for r in by_construction for j in r.judged)


def test_the_whole_surface_judges_the_beakers_claims_from_its_own_runs(folder):
    """The whole-surface column reads claims.json's "surface" (and its own θ_f ± 1°), the diameter's column the
    top level: a number changed in one changes that column alone."""
    numbers = load(folder)
    surface = numbers.claims["surface"]["silica_gel_vs_sand"]
    diameter_before = next(r for r in verdicts.rows(numbers) if r.number == 15).diameter
    surface["r_k_cm"]["silica-gel"] = 0.8 * surface["r_k_cm"]["sand"]
    surface["ratio"] = 0.8
    for key in ("-1", "+1"):
        shifted = numbers.claims["surface_theta_f_range"][key]["claims"]["silica_gel_vs_sand"]
        shifted["ratio"] = 0.8 if key == "-1" else 1.5
    row = next(r for r in verdicts.rows(numbers) if r.number == 15)
    assert row.diameter == diameter_before
    assert row.surface.verdict == "agrees" and "ratio 0.80" in row.surface.ours
    theta = numbers.theta_f
    assert row.surface.theta_range == f"agrees at {theta - 1:g}°; finding at {theta + 1:g}°"
    both = [r.number for r in verdicts.rows(numbers) if r.diameter and r.surface]
    assert both == [10, 11, 12, 13, 14, 15, 16, 17, 18, 23]
    only_surface = [r.number for r in verdicts.rows(numbers) if r.surface and not r.diameter]
    assert only_surface == [19, 20, 21, 22, 29, 30]


def test_rows_that_hold_by_construction_are_not_counted_as_agreement(folder):
    page = (folder / "index.html").read_text()
    rows = verdicts.rows(load(folder))
    counted = verdicts.counts(rows)["diameter"]
    assert counted["by construction"] >= 4 and "by construction" not in verdicts.COUNTED
    assert f'<span class="by-construction">{counted["by construction"]} by construction</span>' in page
    for row in rows:
        assert row.tolerance, f"claim {row.number} names no source for its tolerance"


def test_report_of_a_folder_that_is_no_reproduction_is_refused(tmp_path, capsys):
    assert main(["report", str(tmp_path), "--json"]) == 2
    err = json.loads(capsys.readouterr().out)
    assert err["parameter"] == "folder" and "summary.json" in err["error"]
    assert not (tmp_path / "index.html").exists()


def _chromium():
    for name in ("chromium", "chromium-browser"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@contextlib.contextmanager
def chromium():
    """A headless Chromium driven by Selenium, with the browser's console log kept; skips the test without one."""
    webdriver = pytest.importorskip("selenium.webdriver")
    binary, driver_path = _chromium(), shutil.which("chromedriver")
    if binary is None or driver_path is None:
        pytest.skip("no chromium and chromedriver (Debian: apt-get install chromium chromium-driver)")
    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--hide-scrollbars"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=webdriver.ChromeService(executable_path=driver_path), options=options)
    try:
        yield driver
    finally:
        driver.quit()


@pytest.mark.browser
def test_the_page_in_a_real_browser(folder):
    """Headless Chromium: every image loads, the claim table has every claim with a verdict, the console has
    no error, and at a phone's 390 px the page does not scroll sideways. Screenshots go to
    ``$SANDSPIN_SCREENSHOTS`` (default: the folder)."""
    shots = Path(os.environ.get("SANDSPIN_SCREENSHOTS", folder))
    shots.mkdir(parents=True, exist_ok=True)
    with chromium() as driver:
        driver.set_window_size(1280, 900)
        driver.get((folder / "index.html").as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, i.naturalWidth]);"
        )
        assert len(images) >= 9 and all(done and width > 0 for _, done, width in images), images
        rows = driver.execute_script(
            "return Array.from(document.querySelectorAll('table.claims tbody tr')).map("
            "r => [r.id, r.querySelector('.verdict') ? r.querySelector('.verdict').textContent : null]);"
        )
        assert sorted(r for r, _ in rows) == sorted(f"claim-{c.number}" for c in verdicts.CLAIMS)
        assert all(v in verdicts.VERDICTS for _, v in rows)
        apart = driver.execute_script(
            "return Array.from(document.querySelectorAll('#construction-table .verdict')).map(v => v.textContent);"
        )
        assert apart and set(apart) == {"by construction"}
        lead = driver.execute_script("return document.querySelector('#intro img').naturalWidth;")
        assert lead > 0  # the leading picture: Figure 1's top view
        driver.save_screenshot(str(shots / "report_desktop.png"))
        driver.set_window_size(390, 844)
        driver.get((folder / "index.html").as_uri())
        width = driver.execute_script("return [document.documentElement.scrollWidth, window.innerWidth];")
        assert width[0] <= width[1], width
        driver.save_screenshot(str(shots / "report_390px.png"))
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert errors == []


def test_the_scale_free_row_gives_figure_2s_own_relative_spread(folder):
    """Claim 10 shows R_k's largest deviation from its mean as Figure 2 measured it (a share already)."""
    numbers = load(folder)
    numbers.figure("figure2")["45"] |= {"R_k_mean": 1.2, "R_k_spread": 0.05}
    row = next(r for r in verdicts.rows(numbers) if r.number == 10)
    assert "45°: R_k = 1.200, spread 5.0 %" in row.diameter.ours
