"""Issue 17: the HTML report of a shipped brake model in headless Chromium.

Renders `kirchhoff report models/brakes/liette_caliper.json --simulate --modes`
in Debian's chromium (driven by playwright, never its own browser download),
and checks what an engineer opening the file would see: no console error, one
diagram block per component, a plot with the asked (overlaid) traces, a value
with its unit under the cursor (the pressure `kirchhoff simulate` writes, in
bar), a unit menu that converts it (to MPa), zoom, pan and overlay, and a
screenshot kept as an artefact under target/issue17/.

Run: python3 -m venv .venv && .venv/bin/pip install -r tests/py/requirements.txt &&
     .venv/bin/python -m pytest tests/py
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "brakes" / "liette_caliper.json"
ARTEFACTS = ROOT / "target" / "issue17"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


def kirchhoff_binary():
    """The CLI under test: $KIRCHHOFF_BIN, else the debug build, brought up to date by cargo
    (a no-op when it is), so that a stale binary is never what the test reads."""
    given = os.environ.get("KIRCHHOFF_BIN")
    if given:
        return Path(given)
    subprocess.run(["cargo", "build", "--bin", "kirchhoff"], cwd=ROOT, check=True)
    return ROOT / "target" / "debug" / "kirchhoff"


def top_level_components(model_path):
    """Component names the netlist declares (the file does not extend another)."""
    return list(json.loads(model_path.read_text())["components"].keys())


@pytest.fixture(scope="module")
def report():
    ARTEFACTS.mkdir(parents=True, exist_ok=True)
    out = ARTEFACTS / "liette_caliper_report.html"
    if out.exists():
        out.unlink()
    subprocess.run(
        [str(kirchhoff_binary()), "report", str(MODEL), "--out", str(out),
         "--simulate", "--t-end", "0.4 s", "--modes",
         "--plot-group", "contact_in.N,contact_out.N", "--units", "bar,mm,kN"],
        cwd=ROOT, check=True)
    return out


@pytest.fixture(scope="module")
def page(report):
    if not Path(CHROMIUM).exists():
        message = f"no chromium at {CHROMIUM} (Debian's chromium package; .ci/run installs it)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    from playwright.sync_api import sync_playwright
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            args=["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--no-first-run"])
        pg = browser.new_page(viewport={"width": 1280, "height": 900})
        errors = []
        requests = []
        pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.on("request", lambda r: requests.append(r.url))
        pg.goto(report.as_uri())
        pg.wait_for_selector("body[data-ready='1']", timeout=20000)
        pg.errors = errors
        pg.requests = requests
        yield pg
        browser.close()


def test_issue17_report_opens_without_console_errors_or_network(page):
    assert page.errors == []
    # self-contained: the only request is the file itself
    assert all(u.startswith("file:") or u.startswith("data:") for u in page.requests), page.requests


def test_issue17_report_diagram_has_one_node_per_component(page):
    names = page.eval_on_selector_all(".kirchhoff-diagram g.node", "els => els.map(e => e.dataset.name)")
    assert sorted(names) == sorted(top_level_components(MODEL))


def test_issue17_report_plot_has_the_asked_traces(page):
    traces = page.eval_on_selector_all("#plots .chart", "els => els.map(e => e.dataset.traces)")
    assert "contact_in.N,contact_out.N" in traces, traces
    # every output of the model is plotted once
    plotted = sorted(n for t in traces for n in t.split(","))
    outputs = json.loads(MODEL.read_text())["outputs"]
    assert plotted == sorted(outputs)
    # the overlay shows both normal forces in one legend, in kN
    legend = page.locator("#plots .chart[data-traces='contact_in.N,contact_out.N'] .u-legend")
    assert "contact_in.N" in legend.inner_text() and "contact_out.N" in legend.inner_text()


def hover(page, trace):
    """Move the cursor 80 % along the time axis of the plot of `trace`; the legend's
    (time, first value) texts."""
    chart = page.locator(f"#plots .chart[data-traces='{trace}']")
    over = chart.locator(".u-over")
    over.scroll_into_view_if_needed()
    box = over.bounding_box()
    page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"])
    page.mouse.move(box["x"] + 0.8 * box["width"], box["y"] + 0.5 * box["height"], steps=5)
    values = chart.locator(".u-legend .u-series .u-value")
    return values.nth(0).inner_text(), values.nth(1).inner_text()


@pytest.fixture(scope="module")
def chamber_pressure():
    """chamber.p [Pa] by time from `kirchhoff simulate` itself (the same experiment)."""
    out = subprocess.run(
        [str(kirchhoff_binary()), "simulate", str(MODEL), "--t-end", "0.4 s", "--vars", "chamber.p"],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout
    rows = [line.split(",") for line in out.strip().splitlines()[1:]]
    return [(float(t), float(p)) for t, p in rows]


def expected_at(table, time_text):
    t_text, unit = time_text.split(" ")
    assert unit == "s", time_text
    t = float(t_text)
    # the legend shows 5 significant digits of the row's time: the nearest row
    return min(table, key=lambda r: abs(r[0] - t))[1]


def test_issue17_hover_shows_a_value_with_its_unit(page, chamber_pressure):
    time_text, text = hover(page, "chamber.p")
    value, unit = text.split(" ", 1)
    assert unit == "bar", text
    # the value under the cursor is the simulated pressure at that time, in bar (1 bar = 1e5 Pa)
    p = expected_at(chamber_pressure, time_text)
    assert abs(float(value) - p / 1e5) <= 1e-4 * abs(p / 1e5), (time_text, text, p)
    # 0.32 s is after the ramp: 40 bar with the disc's thickness variation on it
    assert 30.0 < float(value) < 55.0, text
    ARTEFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTEFACTS / "liette_caliper_report.png"), full_page=True)
    assert (ARTEFACTS / "liette_caliper_report.png").stat().st_size > 10000


def test_issue17_unit_menu_converts_the_plots(page, chamber_pressure):
    page.select_option("select[data-dim='Pa']", label="MPa")
    time_text, text = hover(page, "chamber.p")
    value, unit = text.split(" ", 1)
    p = expected_at(chamber_pressure, time_text)
    assert unit == "MPa" and abs(float(value) - p / 1e6) <= 1e-4 * abs(p / 1e6), (time_text, text, p)
    axis = page.locator("#plots .chart[data-traces='chamber.p']").get_attribute("data-y-label")
    assert axis == "[MPa]"
    page.select_option("select[data-dim='Pa']", label="bar")


def time_at(page, trace, fraction):
    """The time the legend shows with the cursor at `fraction` of the plot's width."""
    over = page.locator(f"#plots .chart[data-traces='{trace}'] .u-over")
    over.scroll_into_view_if_needed()
    box = over.bounding_box()
    page.mouse.move(box["x"] + fraction * box["width"], box["y"] + 0.5 * box["height"], steps=3)
    text = page.locator(f"#plots .chart[data-traces='{trace}'] .u-legend .u-value").nth(0).inner_text()
    return float(text.split(" ")[0]), box


def test_issue17_wheel_zooms_and_shift_drag_pans(page):
    trace = "rotor.w"
    t_edge, box = time_at(page, trace, 0.9)
    t_mid, _ = time_at(page, trace, 0.5)
    # the 0.4 s run spans the width: 0.9 of it is 0.36 s
    assert abs(t_edge - 0.36) < 0.01 and abs(t_mid - 0.2) < 0.01, (t_edge, t_mid)
    page.mouse.wheel(0, -300)  # zoom in about the cursor (at mid-width)
    t_edge_zoomed, _ = time_at(page, trace, 0.9)
    assert t_mid < t_edge_zoomed < t_edge - 0.02, (t_mid, t_edge_zoomed, t_edge)
    # Shift+drag to the right pans towards earlier times
    page.keyboard.down("Shift")
    page.mouse.move(box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"])
    page.mouse.down()
    page.mouse.move(box["x"] + 0.7 * box["width"], box["y"] + 0.5 * box["height"], steps=5)
    page.mouse.up()
    page.keyboard.up("Shift")
    t_edge_panned, _ = time_at(page, trace, 0.9)
    assert t_edge_panned < t_edge_zoomed - 0.005, (t_edge_panned, t_edge_zoomed)
    # double-click zooms out to the whole run
    page.mouse.dblclick(box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"])
    t_back, _ = time_at(page, trace, 0.9)
    assert abs(t_back - t_edge) < 0.005, (t_back, t_edge)


def test_issue17_overlay_menu_adds_a_curve(page):
    k = page.eval_on_selector_all(
        "#plots .card", "cs => cs.findIndex(c => c.querySelector('.chart').dataset.traces === 'chamber.p')")
    assert k >= 0
    card = page.locator("#plots .card").nth(k)
    card.locator("select.overlay").select_option(label="rotor.w")
    assert card.locator(".chart").get_attribute("data-traces") == "chamber.p,rotor.w"
    assert "rotor.w" in card.locator(".u-legend").inner_text()


def test_issue17_modes_table_lists_frequency_damping_participation(page):
    headers = page.eval_on_selector_all("#modes th", "els => els.map(e => e.textContent)")
    assert any("frequency" in h for h in headers) and any("damping" in h for h in headers)
    assert any("participation" in h for h in headers)
    rows = page.locator("#modes tbody tr").count()
    assert rows > 3
