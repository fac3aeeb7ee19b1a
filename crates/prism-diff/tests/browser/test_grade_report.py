"""`prism grade`'s report.html in a real browser (Debian's Chromium, driven
by Playwright): the tables and every thumbnail render, and a click on a
column heading sorts. A screenshot is written to PRISM_REPORT_SCREENSHOT
(default: the test's temporary folder), which is how docs/grade-report.png
is made."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[4]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]

SCENE = """#camera 0 0 5 0 0 -1 0 1 0 0.5
#light_num 2
#light_dir 1 0.9 0.8 1 -1 -1
#light_dir 0.3 0.3 0.5 -1 0 -1
#material_num 2
#material 0 0 0 .1 .05 .02 .8 .4 .1 .5 .5 .5 20 0 0 0 1 -1 !m!
#material 0 0 0 .02 .05 .1 .1 .5 .8 0 0 0 1 0 0 0 1 -1 !m!
#shape_sphere 0 0.4 0.3 0 0.9
#shape_sphere 1 -0.9 -0.7 0.5 0.4
"""


def prism_binary():
    dirs = [Path(os.environ["CARGO_TARGET_DIR"])] if os.environ.get("CARGO_TARGET_DIR") else []
    for target in dirs + [ROOT / "target"]:
        for profile in ("debug", "release"):
            exe = target / profile / "prism"
            if exe.exists():
                return exe
    pytest.fail("the prism command is not built (run `cargo build -p prism` first)")


def read_ppm(path):
    data = Path(path).read_bytes()
    head = data.split(maxsplit=4)
    w, h = int(head[1]), int(head[2])
    return w, h, data[len(data) - 3 * w * h:]


def write_ppm(path, w, h, pixels):
    Path(path).write_bytes(b"P6\n%d %d\n255\n" % (w, h) + bytes(pixels))


def make_class(tmp):
    prism = prism_binary()
    scenes = {"pair": SCENE, "shifted": SCENE.replace("0.4 0.3 0 0.9", "-0.6 0.1 0 0.7")}
    manifest = "width = 96\nheight = 72\npoints = 5\n"
    refs = {}
    for name, text in scenes.items():
        (tmp / f"{name}.ray").write_text(text)
        manifest += f'[[scene]]\npath = "{name}.ray"\n'
        subprocess.run([prism, "render", str(tmp / f"{name}.ray"), "-q", "-o", str(tmp / f"{name}.ppm"),
                        "--width", "96", "--height", "72"], check=True)
        refs[name] = read_ppm(tmp / f"{name}.ppm")
    (tmp / "class.toml").write_text(manifest)
    subs = tmp / "subs"
    for student in ["ada", "ben", "cleo", "dev", "eli"]:
        (subs / student).mkdir(parents=True)
        for name, (w, h, px) in refs.items():
            out = subs / student / f"{name}.ppm"
            if student == "ben" and name == "pair":  # rows bottom to top
                rows = [px[y * 3 * w:(y + 1) * 3 * w] for y in range(h)]
                write_ppm(out, w, h, b"".join(reversed(rows)))
            elif student == "cleo" and name == "shifted":  # forgot it
                continue
            elif student == "dev" and name == "pair":  # cut short
                out.write_bytes(b"P6\n96 72\n255\n" + px[:100])
            elif student == "eli":  # one level of noise
                write_ppm(out, w, h, [min(255, v + (i % 3 == 0)) for i, v in enumerate(px)])
            else:
                shutil.copy(tmp / f"{name}.ppm", out)
    subprocess.run([prism, "grade", str(tmp / "class.toml"), str(subs), "-o", str(tmp / "out")],
                   check=True)
    return tmp / "out" / "report.html"


def test_report_renders_and_sorts(tmp_path):
    report = make_class(tmp_path)
    shot = Path(os.environ.get("PRISM_REPORT_SCREENSHOT", tmp_path / "grade-report.png"))
    with sync_playwright() as p:
        browser = p.chromium.launch_persistent_context(
            str(tmp_path / "profile"), executable_path=CHROMIUM, headless=True, args=ARGS,
            viewport={"width": 1500, "height": 1000})
        try:
            page = browser.new_page()
            page.goto(report.as_uri())
            page.wait_for_load_state("load")
            cells = page.locator("#cells tbody tr")
            assert cells.count() == 10
            assert page.locator("#students tbody tr").count() == 5
            # Every thumbnail decoded: shared references filled in by the
            # script, cell images from their own data: URIs.
            widths = page.eval_on_selector_all(
                "img", "imgs => imgs.map(i => i.complete ? i.naturalWidth : 0)")
            assert len(widths) >= 2 + 10 + 1, widths
            assert all(w > 0 for w in widths), widths
            rows = page.eval_on_selector_all(
                "#cells tbody tr", "rs => rs.map(r => [r.cells[0].textContent, r.cells[1].textContent,"
                                   " r.cells[2].textContent, r.cells[11].textContent])")
            by_cell = {(s, n): (res, attr) for s, n, res, attr in rows}
            assert by_cell[("ben", "pair")][0] == "differs"
            assert "upside down" in by_cell[("ben", "pair")][1]
            assert by_cell[("cleo", "shifted")][0] == "missing"
            assert by_cell[("dev", "pair")][0] == "unreadable"
            assert by_cell[("eli", "pair")][0] == "pass"
            # eli's images pass without being identical: their FLIP and
            # heatmap are not computed by default, and the page says so.
            flip = page.eval_on_selector_all(
                "#cells tbody tr", "rs => rs.map(r => [r.cells[0].textContent, r.cells[9].textContent,"
                                   " r.cells[9].title, r.cells[14].textContent])")
            eli = [f for f in flip if f[0] == "eli"]
            assert len(eli) == 2 and all(f[1] == "—" and f[3] == "—" for f in eli), flip
            assert all("not computed" in f[2] for f in eli), eli
            assert [f[1] for f in flip if f[0] == "ben"][0] not in ("—", "–"), flip
            assert page.locator("#flip-legend").is_visible()
            page.screenshot(path=str(shot), full_page=True)

            # Sorting: the student column descending after two clicks...
            head = page.locator("#cells thead th", has_text="student")
            head.click()
            head.click()
            assert head.get_attribute("aria-sort") == "descending"
            assert cells.first.locator("td").first.text_content() == "eli"
            # ...and by points ascending, failures first.
            page.locator("#cells thead th", has_text="points").click()
            assert cells.first.locator("td").nth(3).text_content().startswith("0 /")
            assert cells.last.locator("td").nth(3).text_content().startswith("5 /")
            # The totals table sorts numerically: 10 points before 5.
            totals = page.locator("#students thead th", has_text="points")
            totals.click()
            totals.click()
            first = page.locator("#students tbody tr").first.locator("td")
            assert first.nth(1).text_content() == "10 / 10"
        finally:
            browser.close()
    assert shot.stat().st_size > 10_000
