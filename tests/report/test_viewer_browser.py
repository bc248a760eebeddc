"""`spikenav view` in real headless Chromium: the page plans exactly like `spikenav plan`.

Clicks go to the waypoints' circles like a user's; the page's numbers are compared with the
text `spikenav plan` prints, and the in-page planner with the Python engine on many pairs.
"""

from __future__ import annotations

import io
import json
import re
import signal
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from spikenav.cli.main import main
from spikenav.model import Model

ISLAND = [(6, 7), (6, 8), (7, 7), (7, 8)]  # cut off by the ring below: unreachable from the rest
RING = [(5, 6), (5, 7), (5, 8), (6, 6), (7, 6)]


@pytest.fixture(scope="module")
def island_model(tmp_path_factory):
    """8x9 grid, a walled-off corner, random layers with many equal values (ties)."""
    rng = np.random.default_rng(7)
    m = Model.grid(8, 9, spacing_m=5.0, removed=RING + [(2, 3), (3, 3)], origin=(33.6459, -117.8427), rotation_deg=20)
    for name in m.layers.names:
        m.layers[name] = (
            rng.choice([1.0, 2.5, 4.0, 7.0, 10.0], m.graph.n_edges)
            if name != "slope"
            else 1 + 9 * rng.random(m.graph.n_edges)
        )
    d = tmp_path_factory.mktemp("island")
    path = m.save(d / "island.npz")
    assert main(["view", str(path), "-o", str(d / "view.html")]) == 0
    return path, d / "view.html"


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    from spikenav.learning.agent import TrainConfig, train

    run = tmp_path_factory.mktemp("run") / "run"
    # the text rule and isotropic goals (this page's figures were set with them): every delay into an
    # entered waypoint moves, so 5 trials already colour the map (the driven rule moves only driven edges)
    train(run, TrainConfig(trials=5, seed=3, eprop_rule="text", exploration="isotropic"))
    assert main(["view", str(run), "-o", str(run / "view.html"), "--checkpoints", "5"]) == 0
    return run


def _plan_cli(capsys, model, s, g, *extra):
    capsys.readouterr()
    code = main(["plan", "--model", str(model), "--start", f"{s[0]},{s[1]}", "--goal", f"{g[0]},{g[1]}", *extra])
    out = capsys.readouterr()
    return code, out.out, out.err


def _click(page, rc):
    page.locator(f'circle.wp[data-rc="{rc[0]},{rc[1]}"]').click()


def test_clicked_routes_equal_spikenav_plan(island_model, open_page, shots, capsys):
    model_path, page_path = island_model
    g = Model.grid(8, 9, removed=RING + [(2, 3), (3, 3)]).graph
    cells = [g.cell(i) for i in range(g.n_nodes)]
    rng = np.random.default_rng(11)
    pairs = [((0, 0), (7, 8))]  # the island: unreachable
    while len(pairs) < 20:
        a, b = (cells[int(i)] for i in rng.choice(len(cells), 2, replace=False))
        pairs.append((a, b))
    w = open_page(page_path.as_uri())
    page = w.page
    unreachable = 0
    for k, (s, t) in enumerate(pairs):
        _click(page, s)
        _click(page, t)
        code, out, err = _plan_cli(capsys, model_path, s, t)
        message = page.inner_text("#message")
        if code != 0:
            assert "no path" in err
            assert "No route" in message and "unreachable" in message
            assert page.get_attribute("#message", "class") == "error"
            unreachable += 1
            continue
        lines = out.strip().splitlines()
        shown = page.inner_text("#result").splitlines()
        assert shown[0].replace("\n", " ") == lines[0], (s, t)
        # "N steps, L m, normalized cost C, delay cost D, S spikes": the same text as the CLI's
        assert shown[1] == lines[1].rsplit(",", 1)[0], (s, t)
        if k == 3:
            page.wait_for_selector("#map[data-wave-done]")
            page.screenshot(path=str(shots / "viewer_route_1280.png"))
    assert unreachable >= 1
    assert not w.problems, w.problems
    assert all(u.startswith(("file:", "data:")) for u in w.requests), w.requests


def test_in_page_planner_equals_engine_on_many_pairs(trained_run, open_page):
    """Every readout and a finer delay resolution: path, delay cost, float sums bit for bit."""
    from spikenav.model import load

    model = load(trained_run / "model.npz")
    w = open_page((trained_run / "view.html").as_uri())
    page = w.page
    n = model.graph.n_nodes
    rng = np.random.default_rng(5)
    pairs = [tuple(int(v) for v in rng.choice(n, 2, replace=False)) for _ in range(300)]
    for readout, res in (("causal", 1), ("legacy", 1), ("causal", 3)):
        page.select_option("#readout", readout)
        page.fill("#resolution", str(res))
        page.dispatch_event("#resolution", "change")
        got = page.evaluate(
            """(pairs) => pairs.map(([a, b]) => { const r = window.spikenavViewer.planNodes(a, b);
            return r.error ? null : [r.path, r.delayCost, r.normalizedCost, r.lengthM, r.order.length]; })""",
            pairs,
        )
        for (a, b), js in zip(pairs, got):
            r = model.plan(a, b, readout=readout, delay_resolution=res)
            assert js is not None
            assert js[0] == r.nodes and js[1] == r.delay_cost, (readout, res, a, b)
            assert js[2] == r.normalized_cost and js[3] == r.length_m, (readout, res, a, b)
            assert js[4] == r.spikes
    assert not w.problems, w.problems


def _png(page, selector=None) -> np.ndarray:
    data = page.locator(selector).screenshot() if selector else page.screenshot()
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.int16)


def test_trial_slider_and_true_layers(trained_run, open_page, shots, capsys):
    w = open_page((trained_run / "view.html").as_uri())
    page = w.page
    final = _png(page, "#map")
    assert final.std() > 10  # a drawn map, not a blank box
    slider = page.locator("#trial")
    assert int(slider.get_attribute("max")) >= 3
    slider.fill("0")  # the untrained map: every edge never driven, so grey
    untrained = _png(page, "#map")
    assert np.abs(final - untrained).mean() > 1.0
    assert "untrained" in page.inner_text("#trial-label")
    slider.fill("2")
    label = page.inner_text("#trial-label")
    trial = int(re.search(r"after trial (\d+)", label).group(1))
    cells = page.evaluate("Array.from(document.querySelectorAll('circle.wp')).map(c => c.dataset.rc)")
    s, t = cells[0], cells[-1]
    page.locator(f'circle.wp[data-rc="{s}"]').click()
    page.locator(f'circle.wp[data-rc="{t}"]').click()
    command = page.inner_text("#command")
    assert f"checkpoints/trial_{trial:04d}.npz" in command
    code, out, _ = _plan_cli(
        capsys,
        trained_run / "checkpoints" / f"trial_{trial:04d}.npz",
        tuple(map(int, s.split(","))),
        tuple(map(int, t.split(","))),
    )
    assert code == 0 and page.inner_text("#result").splitlines()[0] == out.splitlines()[0]
    page.check("#kind-true")  # the world's true layers
    assert page.evaluate("document.getElementById('trial').disabled")
    true_map = _png(page, "#map")
    assert np.abs(true_map - untrained).mean() > 1.0
    page.screenshot(path=str(shots / "viewer_true_layers.png"))
    assert not w.problems, w.problems


@pytest.mark.parametrize("width,height", [(1280, 800), (390, 844)])
def test_viewer_fits_desktop_and_phone(island_model, open_page, shots, width, height):
    _, page_path = island_model
    w = open_page(page_path.as_uri(), width, height)
    page = w.page
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    box = page.locator("#map").bounding_box()
    assert box["width"] > 0.8 * min(width, 600) and box["x"] >= 0 and box["x"] + box["width"] <= width + 0.5
    _click(page, (0, 0))
    _click(page, (4, 4))
    assert "->" in page.inner_text("#result")
    page.screenshot(path=str(shots / f"viewer_{width}x{height}.png"), full_page=True)
    assert not w.problems, w.problems


def test_serve_on_loopback(island_model, open_page):
    model_path, _ = island_model
    out = model_path.parent / "served.html"
    proc = subprocess.Popen(
        [sys.executable, "-m", "spikenav.cli", "view", str(model_path), "-o", str(out), "--serve", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = None
        for _ in range(5):
            line = proc.stdout.readline()
            m = re.search(r"serving (http://127\.0\.0\.1:\d+/)", line)
            if m:
                url = m.group(1)
                break
        assert url, proc.stderr.read() if proc.poll() is not None else "no URL printed"
        w = open_page(url)
        _click(w.page, (0, 0))
        _click(w.page, (1, 2))
        assert "->" in w.page.inner_text("#result")
        assert not w.problems, w.problems
        assert all(u.startswith((url, "data:")) for u in w.requests), w.requests
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_view_refuses_bad_input(tmp_path, capsys):
    assert main(["view", str(tmp_path / "missing.npz")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not exist" in err
    (tmp_path / "notarun").mkdir()
    assert main(["view", str(tmp_path / "notarun")]) == 2
    assert "not a training run" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.html"))


def test_page_data_is_exact(island_model):
    """The page's arrays decode to the model's values bit for bit (what the browser plans on)."""
    import base64

    from spikenav.model import load
    from spikenav.viewer import export_data

    model_path, _ = island_model
    m = load(model_path)
    data = export_data(model_path)
    for name in m.layers.names:
        got = np.frombuffer(base64.b64decode(data["learned"][-1]["values"][name]), "<f8")
        assert np.array_equal(got, m.layers[name])
    elen = np.frombuffer(base64.b64decode(data["graph"]["elen"]), "<f8")
    assert np.array_equal(elen, m.graph.edge_length_m)
    assert json.loads(json.dumps(data)) == data


def test_rounding_and_formatting_match_python(island_model, open_page):
    """The page's rint (half to even), pairwise sums and 2-decimal text equal numpy's and Python's."""
    _, page_path = island_model
    w = open_page(page_path.as_uri())
    rng = np.random.default_rng(0)
    halves = [0.5, 1.5, 2.5, 3.5, 9.5, 10.5, 4.4999999999999991, 4.5000000000000009]
    values = [0.125, 0.375, 2.675, 1.005, 12.345, 0.0, 5.0] + list(1 + 99 * rng.random(200))
    arrays = [list(1 + 9 * rng.random(n)) for n in (1, 7, 8, 9, 15, 16, 17, 130, 300)]
    got = w.page.evaluate(
        """([h, v, a]) => [h.map(SWP.rint), v.map(x => SWP.fixed(x, 2)),
                             a.map(x => SWP.pairwiseSum(Float64Array.from(x), 0, x.length))]""",
        [halves, values, arrays],
    )
    assert got[0] == [float(np.rint(x)) for x in halves]
    assert got[1] == [f"{x:.2f}" for x in values]
    assert got[2] == [float(np.asarray(x).sum()) for x in arrays]


def test_imported_map_is_not_never_driven(tmp_path, open_page, capsys):
    """On an imported Nav2 map cost 1 is free floor, not 'never driven': no edge is grey."""
    img = np.full((10, 12), 254, np.uint8)
    img[2:8, 6] = 0
    img[1, 1:4] = 150  # a few costlier cells (scale mode)
    (tmp_path / "m.pgm").write_bytes(b"P5\n12 10\n255\n" + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n"
    )
    assert main(["import-map", str(tmp_path / "m.yaml"), "-o", str(tmp_path / "m.npz")]) == 0
    from spikenav.model import load

    plain = load(tmp_path / "m.npz")
    bare = Model(plain.graph, plain.layers, meta={})  # the same costs, not known to be imported
    bare.save(tmp_path / "bare.npz")
    strokes = {}
    for name in ("m", "bare"):
        assert main(["view", str(tmp_path / f"{name}.npz"), "-o", str(tmp_path / f"{name}.html")]) == 0
        page = open_page((tmp_path / f"{name}.html").as_uri()).page
        strokes[name] = page.evaluate(
            "Array.from(document.querySelectorAll('#map line')).map(l => l.getAttribute('stroke'))"
        )
        strokes[name + " legend"] = page.evaluate("document.getElementById('legend').textContent")
    grey = {s for s in strokes["bare"]} - {s for s in strokes["m"]}
    assert grey, "the bare model greys its cost-1 edges"
    assert len(strokes["m"]) == plain.graph.n_edges and not (set(strokes["m"]) & grey)
    assert "never driven" in strokes["bare legend"] and "never driven" not in strokes["m legend"]
