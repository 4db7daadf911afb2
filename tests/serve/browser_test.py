#!/usr/bin/python3
"""The editor as a person uses it, in Debian's headless chromium driven through its DevTools
protocol (python3-websocket): open the page, drag a control curve and see the blendshape
curves rebuilt, select a span with the keyboard's tool key and fill it with the GAN, undo
with Ctrl+Z; set two keyframes in the span (a double click, and K at the playhead) and fill
through them; save, and check the saved file against what the page shows; clean the span;
reload the take from disk and undo that; open a second take beside the first and see its
curves drawn beside the edited take's; take a screenshot; see the face change when the
frame is scrubbed or played; draw a stroke, and scale, offset, smooth and reset a selected
span, each changing that curve inside the span only and the blendshape curves (and, for the
stroke, the edited face).

  browser_test.py --mograd build/train/mograd --fixture build/tests/serve/serve_fixture \
                  --chromium /usr/bin/chromium --work /tmp/editor [--screenshot docs/editor.png]
                  [--bench 200] [--model editing.h5]

--bench N also drags a control through N mouse moves and prints the page's measured edit →
redraw times (docs/editor.md). --model replaces the fixture's untrained editing model by a
trained one (the README's screenshot uses `make demo`'s, or one of `mograd train regressor`). Everything runs on 127.0.0.1; the browser is started with the
flags that keep it off the network.
"""
import argparse
import base64
import csv
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

import websocket


class Page:
    """One DevTools session on a page target: commands by id, events kept for inspection."""

    def __init__(self, ws_url):
        self.ws = websocket.create_connection(ws_url, timeout=30, suppress_origin=True)
        self.next_id = 0
        self.exceptions = []

    def send(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("method") == "Runtime.exceptionThrown":
                self.exceptions.append(msg["params"]["exceptionDetails"])
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    def eval(self, expression):
        r = self.send("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression[:80]}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait(self, expression, what, timeout=20):
        end = time.time() + timeout
        while time.time() < end:
            try:
                if self.eval(expression):
                    return
            except RuntimeError:  # the page is still loading
                pass
            time.sleep(0.05)
        status = self.eval("(document.getElementById('status') || document.body || {}).textContent")
        raise AssertionError(f"timed out waiting for {what} (page status: {status})")

    def mouse(self, kind, x, y, buttons=1, clicks=1):
        self.send("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", buttons=buttons, clickCount=clicks)

    def drag(self, start, end, steps, pause=0.0):
        self.mouse("mousePressed", *start)
        for i in range(1, steps + 1):
            self.mouse("mouseMoved", start[0] + (end[0] - start[0]) * i / steps, start[1] + (end[1] - start[1]) * i / steps)
            if pause:
                time.sleep(pause)
        self.mouse("mouseReleased", *end, buttons=0)

    def key(self, key, code, vk, modifiers=0):
        for kind in ("keyDown", "keyUp"):
            self.send("Input.dispatchKeyEvent", type=kind, key=key, code=code, windowsVirtualKeyCode=vk, modifiers=modifiers)

    def click(self, element_id):
        x, y = self.center(f"document.getElementById('{element_id}')")
        self.mouse("mousePressed", x, y)
        self.mouse("mouseReleased", x, y, buttons=0)

    def center(self, element):
        r = self.eval(f"(() => {{ const r = {element}.getBoundingClientRect(); return [r.left + r.width / 2, r.top + r.height / 2]; }})()")
        return r[0], r[1]


def canvas_point(page, frame, control_row, dy=0):
    """Page coordinates of `frame` in row `control_row` of the control canvas (its middle + dy)."""
    return page.eval(f"""(() => {{
        const E = window.mogradEditor, c = document.getElementById('controls-canvas'), r = c.getBoundingClientRect();
        const h = c.height / E.session.controls.length;
        const x = 150 + ({frame} / (E.takes[E.take].frames - 1)) * (c.width - 158);
        return [r.left + x * r.width / c.width, r.top + ({control_row} + 0.5) * h * r.height / c.height + ({dy})];
    }})()""")


def weights_canvas_point(page, frame):
    """Page coordinates of `frame` in the middle of the blendshape canvas."""
    return page.eval(f"""(() => {{
        const E = window.mogradEditor, c = document.getElementById('weights-canvas'), r = c.getBoundingClientRect();
        const x = 150 + ({frame} / (E.takes[E.take].frames - 1)) * (c.width - 158);
        return [r.left + x * r.width / c.width, r.top + r.height / 2];
    }})()""")


def colour_pixels(page, canvas_id, rgb, tolerance=40):
    """How many pixels of a canvas are near the colour `rgb` (antialiased lines included)."""
    return page.eval(f"""(() => {{
        const c = document.getElementById('{canvas_id}'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        const [r, g, b] = {list(rgb)};
        let n = 0;
        for (let i = 0; i < d.length; i += 4)
            if (d[i + 3] > 0 && Math.abs(d[i] - r) + Math.abs(d[i + 1] - g) + Math.abs(d[i + 2] - b) < {tolerance}) n += 1;
        return n;
    }})()""")


BESIDE = (0x9C, 0x27, 0xB0)  # the other take's curves (editor.js)


def snapshot(page, canvas_id, name):
    """Keeps the pixels of a canvas in the page as `name`, for changed_pixels."""
    page.eval(f"""(() => {{
        const c = document.getElementById('{canvas_id}');
        (window.testShots = window.testShots || {{}})['{name}'] = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        return 0;
    }})()""")


def changed_pixels(page, a, b):
    """How many pixels differ between two snapshots of the same canvas."""
    return page.eval(f"""(() => {{
        const x = window.testShots['{a}'], y = window.testShots['{b}'];
        let n = 0;
        for (let i = 0; i < x.length; i += 4)
            if (x[i] !== y[i] || x[i + 1] !== y[i + 1] || x[i + 2] !== y[i + 2] || x[i + 3] !== y[i + 3]) n += 1;
        return n;
    }})()""")


def set_frame(page, frame):
    page.eval(f"(() => {{ const s = document.getElementById('scrub'); s.value = {frame}; s.oninput(); }})()")


def start_server(args, work):
    # Started in the work dir with its files named as a user in that dir names them: the page
    # (and the screenshot) shows "take.h5", not the work dir's path.
    cmd = [os.path.abspath(args.mograd), "--threads", "1", "serve", "--model", "model.h5", "--in", "take.h5", "--gan", "gan.h5",
           "--gan", "gan_keyframes.h5", "--cleaner", "cleaner.h5", "--port", "0"]
    server = subprocess.Popen(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    end = time.time() + 60
    while time.time() < end:
        line = server.stdout.readline()
        if not line:
            raise AssertionError(f"mograd serve exited: {server.stderr.read()}")
        m = re.search(r"open (http://127\.0\.0\.1:\d+/)", line)
        if m:
            return server, m.group(1)
    raise AssertionError("mograd serve printed no URL")


def start_browser(args, url, profile):
    cmd = [args.chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={profile}", "--remote-debugging-port=0", "--window-size=1500,1400", url]
    browser = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    port_file = os.path.join(profile, "DevToolsActivePort")
    end = time.time() + 30
    while time.time() < end and not os.path.exists(port_file):
        time.sleep(0.05)
    time.sleep(0.2)
    port = int(open(port_file).read().split()[0])
    for _ in range(100):
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
        pages = [t for t in targets if t["type"] == "page" and t["url"].startswith(url)]
        if pages:
            return browser, pages[0]["webSocketDebuggerUrl"]
        time.sleep(0.1)
    raise AssertionError("chromium opened no page")


def weights(page):
    return page.eval("window.mogradEditor.takes[window.mogradEditor.take].current.weights")


def total_change(a, b, frames=None):
    return sum(abs(x - y) for ca, cb in zip(a, b) for t, (x, y) in enumerate(zip(ca, cb)) if frames is None or t in frames)


def run(args, work, profile):
    server, url = start_server(args, work)
    browser = None
    try:
        browser, ws_url = start_browser(args, url, profile)
        page = Page(ws_url)
        page.send("Runtime.enable")
        page.wait("document.getElementById('status').textContent === 'ready'", "the page to load")
        E = "window.mogradEditor"
        frames = page.eval(f"{E}.takes[0].frames")
        assert frames == 202, frames
        shown = page.eval("document.getElementById('take-name').textContent")
        assert shown.startswith("take.h5 · 202 frames · "), shown
        original = weights(page)

        # Drag inner_lip_vertical (row 0) up around frame 100: previews while dragging, one
        # edit when released, and the blendshape curves follow.
        page.drag(canvas_point(page, 100, 0), canvas_point(page, 100, 0, dy=-20), steps=8, pause=0.02)
        page.wait(f"{E}.stats.edits === 1 && !{E}.inflight && !{E}.work", "the drag's edit")
        assert page.eval(f"{E}.takes[0].undo") == 1
        edited = weights(page)
        change = total_change(original, edited)
        assert change > 0.05, f"the blendshape curves did not change (Σ|Δ| = {change})"
        lip = page.eval(f"[{E}.takes[0].original.controls.inner_lip_vertical[100], {E}.takes[0].current.controls.inner_lip_vertical[100]]")
        assert lip[1] > lip[0] + 0.01, lip
        print(f"drag: inner_lip_vertical at frame 100 {lip[0]:.3f} → {lip[1]:.3f} cm; blendshapes Σ|Δ| = {change:.2f}")

        # S selects the span tool; drag across frames 60..90; fill it, keep the second candidate.
        page.key("s", "KeyS", 83)
        assert page.eval("document.querySelector('input[name=tool]:checked').value") == "select"
        page.drag(canvas_point(page, 60, 3), canvas_point(page, 90, 3), steps=5)
        span = page.eval(f"{E}.selection")
        assert span == {"first": 60, "end": 91}, span
        page.click("fill")
        page.wait(f"{E}.candidates && {E}.candidates.candidates.length === 3", "three fills")
        page.eval(f"document.querySelectorAll('#candidates input')[1].click()")
        page.click("fill-apply")
        page.wait(f"{E}.takes[0].undo === 2 && !{E}.candidates", "the fill to be kept")
        filled = weights(page)
        inside, outside = total_change(edited, filled, range(60, 91)), total_change(edited, filled, set(range(202)) - set(range(60, 91)))
        assert inside > 0 and outside == 0, (inside, outside)
        print(f"fill 60:91: Σ|Δ| inside {inside:.2f}, outside {outside}")

        # Ctrl+Z takes the fill back.
        page.key("z", "KeyZ", 90, modifiers=2)
        page.wait(f"{E}.takes[0].undo === 1", "undo")
        assert weights(page) == edited, "undo did not restore the animation before the fill"

        # Keyframes guidance: a keyframe outside the span is refused with a message; a double
        # click on the blendshape curves sets one at frame 66, K at the playhead one at 82;
        # the fill keeps both poses and changes the span only.
        page.eval("document.getElementById('guide').value = 'keyframes'")
        page.eval("(() => { const s = document.getElementById('scrub'); s.value = 20; s.oninput(); })()")
        page.key("k", "KeyK", 75)
        page.wait("document.getElementById('status').textContent.includes('outside the span 60:91')", "the keyframe refused")
        x, y = weights_canvas_point(page, 66)
        page.mouse("mousePressed", x, y)
        page.mouse("mouseReleased", x, y, buttons=0)
        page.mouse("mousePressed", x, y, clicks=2)
        page.mouse("mouseReleased", x, y, buttons=0, clicks=2)
        page.wait(f"{E}.frame === 66 && {E}.keys[0].length === 1", "a keyframe by double click")
        page.eval("(() => { const s = document.getElementById('scrub'); s.value = 82; s.oninput(); })()")
        page.key("k", "KeyK", 75)
        assert page.eval(f"{E}.keys[0]") == [66, 82], page.eval(f"{E}.keys[0]")
        assert page.eval("document.getElementById('keys-text').textContent") == "keys 66, 82"
        page.click("fill")
        page.wait(f"{E}.candidates && {E}.candidates.guide === 'keyframes'", "the keyframe fills")
        assert page.eval(f"{E}.candidates.keyframes") == [66, 82]
        page.click("fill-apply")
        page.wait(f"{E}.takes[0].undo === 2 && !{E}.candidates", "the keyframe fill to be kept")
        keyed = weights(page)
        outside = total_change(edited, keyed, set(range(202)) - set(range(60, 91)))
        at_keys = total_change(edited, keyed, {66, 82})
        between = total_change(edited, keyed, set(range(60, 91)) - {66, 82})
        assert outside == 0 and at_keys == 0 and between > 0, (outside, at_keys, between)
        print(f"keyframes fill 60:91 through 66 and 82: Σ|Δ| between {between:.2f}, at the keys {at_keys}, outside {outside}")
        page.key("z", "KeyZ", 90, modifiers=2)
        page.wait(f"{E}.takes[0].undo === 1", "undo of the keyframe fill")
        assert weights(page) == edited

        # Save as plain CSV and read it back.
        page.eval("document.getElementById('save-path').value = 'saved.csv'")
        page.click("save")
        page.wait("document.getElementById('status').textContent.startsWith('saved')", "the save")
        with open(os.path.join(work, "saved.csv")) as f:
            rows = list(csv.reader(f))
        channels = page.eval(f"{E}.session.channels")
        header = rows[0]
        assert header[0] == "time" and header[1:] == channels, header[:4]
        worst = max(abs(float(rows[1 + t][1 + c]) - edited[c][t]) for c in range(len(channels)) for t in range(frames))
        assert worst < 1e-6, worst
        print(f"saved.csv: {len(rows) - 1} frames × {len(channels)} channels, as shown (max |Δ| {worst:g})")

        # The cleaner over the selected span only.
        page.click("clean-span")
        page.wait(f"{E}.takes[0].undo === 2", "the clean")
        cleaned = weights(page)
        inside, outside = total_change(edited, cleaned, range(60, 91)), total_change(edited, cleaned, set(range(202)) - set(range(60, 91)))
        assert inside > 0 and outside == 0, (inside, outside)
        print(f"clean 60:91: Σ|Δ| inside {inside:.2f}, outside {outside}")

        # Reload: the file as read, as one undo step that Ctrl+Z takes back.
        page.click("reload")
        page.wait(f"{E}.takes[0].undo === 3", "the reload")
        assert weights(page) == original, "reload did not bring back the take as read"
        said = page.eval("document.getElementById('status').textContent")
        assert said.startswith("reloaded ") and "take.h5 from disk (Ctrl+Z undoes the reload)" in said, said
        page.key("z", "KeyZ", 90, modifiers=2)
        page.wait(f"{E}.takes[0].undo === 2", "undo of the reload")
        assert weights(page) == cleaned, "undo after reload did not bring the edits back"

        # A second take beside the first.
        page.eval("document.getElementById('open-path').value = 'second.csv'")
        page.click("open")
        page.wait(f"{E}.takes.length === 2", "the second take")
        assert not page.eval("document.getElementById('second-take').hidden")
        # Its curves are drawn beside the edited take's (purple), and go when unticked.
        beside = {c: colour_pixels(page, c, BESIDE) for c in ("controls-canvas", "weights-canvas")}
        assert all(n > 500 for n in beside.values()), beside
        page.click("overlay-other")
        assert all(colour_pixels(page, c, BESIDE) == 0 for c in beside), "the other take's curves stayed"
        page.click("overlay-other")
        # Switching the take edits the second one, with the first beside it.
        page.eval("(() => { const s = document.getElementById('take-select'); s.value = '1'; s.dispatchEvent(new Event('change')); })()")
        assert page.eval(f"{E}.take") == 1 and colour_pixels(page, "controls-canvas", BESIDE) > 500
        assert page.eval("document.getElementById('overlay-name').textContent") == "take.h5"
        page.eval("(() => { const s = document.getElementById('take-select'); s.value = '0'; s.dispatchEvent(new Event('change')); })()")
        print(f"second take: its curves beside the first's ({beside['controls-canvas']} + {beside['weights-canvas']} purple pixels)")
        # The page opened again shows the takes the server holds, the second beside the first.
        page.send("Page.reload")
        page.wait("document.getElementById('status').textContent === 'ready'", "the page to load again")
        assert page.eval("document.getElementById('take-select').options.length") == 2
        assert not page.eval("document.getElementById('second-take').hidden")
        assert colour_pixels(page, "controls-canvas", BESIDE) > 500

        # Scrub to the edited frame for the picture.
        page.eval(f"(() => {{ {E}.selection = {{first: 60, end: 91}}; document.getElementById('scrub').value = 100; document.getElementById('scrub').oninput(); }})()")
        # The README's picture shows the edit and the fill, not the span the fixture's
        # untrained cleaner cleaned (its drift ramps every curve): that step is undone for it,
        # and redone after.
        if args.screenshot:
            page.key("z", "KeyZ", 90, modifiers=2)
            page.wait(f"{E}.takes[0].undo === 1", "undo of the clean for the picture")
        shot = page.send("Page.captureScreenshot", format="png")
        png = base64.b64decode(shot["data"])
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000
        with open(os.path.join(work, "editor.png"), "wb") as f:
            f.write(png)
        if args.screenshot:
            shutil.copyfile(os.path.join(work, "editor.png"), args.screenshot)
            page.key("z", "KeyZ", 90, modifiers=10)  # Ctrl+Shift+Z: redo
            page.wait(f"{E}.takes[0].undo === 2", "redo of the clean")
            assert weights(page) == cleaned, "redo did not bring the clean back"

        # The face follows the playhead: scrubbing to another frame redraws both faces, and
        # Play advances the frame and redraws them again.
        set_frame(page, 20)
        snapshot(page, "face-edited", "frame20")
        set_frame(page, 100)
        snapshot(page, "face-edited", "frame100")
        scrubbed = changed_pixels(page, "frame20", "frame100")
        assert scrubbed > 50, f"the face did not change from frame 20 to 100 ({scrubbed} pixels)"
        page.click("play")
        page.wait(f"{E}.frame >= 104", "Play to advance the frame")
        page.click("play")
        assert not page.eval(f"{E}.playing") and page.eval("document.getElementById('play').textContent") == "Play"
        played_to = page.eval(f"{E}.frame")
        snapshot(page, "face-edited", "played")
        played = changed_pixels(page, "frame100", "played")
        assert played > 0, f"Play moved the playhead to {played_to} but the face stayed"
        assert page.eval("document.getElementById('frame-text').textContent") == f"frame {played_to} / 201"
        print(f"face: {scrubbed} pixels changed from frame 20 to 100, {played} after Play to frame {played_to}")

        # The other tools on the control curves, each one undo step that the model answers
        # with new blendshape curves. Draw (P): a level stroke over frames 120..150 of row 1
        # sets those frames to the mouse's height, joining the frames between; the playhead
        # inside it, the edited face changes and the original does not.
        controls = page.eval(f"{E}.session.controls.map((c) => c.name)")
        row_height = page.eval(f"document.getElementById('controls-canvas').getBoundingClientRect().height / {len(controls)}")

        def state():
            return page.eval(f"{E}.takes[0].current")

        def committed(edits, what):
            page.wait(f"{E}.stats.edits === {edits} && !{E}.inflight && !{E}.work", what)

        before, undo0 = state(), page.eval(f"{E}.takes[0].undo")
        set_frame(page, 135)
        for face in ("face-original", "face-edited"):
            snapshot(page, face, f"{face}-before")
        page.key("p", "KeyP", 80)
        assert page.eval("document.querySelector('input[name=tool]:checked').value") == "draw"
        drawn_name = controls[1]
        page.drag(canvas_point(page, 120, 1, dy=-0.3 * row_height), canvas_point(page, 150, 1, dy=-0.3 * row_height), steps=10, pause=0.01)
        committed(1, "the stroke's edit")
        drawn = state()
        was, now = before["controls"][drawn_name], drawn["controls"][drawn_name]
        level = now[120:151]
        assert max(level) - min(level) < 1e-5, f"a level stroke gave {min(level)}..{max(level)}"
        assert max(abs(a - b) for a, b in zip(was[120:151], level)) > 0.01, "the stroke changed nothing"
        assert now[:120] == was[:120] and now[151:] == was[151:], "the stroke changed frames outside it"
        assert all(drawn["controls"][c] == before["controls"][c] for c in controls if c != drawn_name)
        assert page.eval(f"{E}.takes[0].undo") == undo0 + 1
        stroke_change = total_change(before["weights"], drawn["weights"])
        assert stroke_change > 0.01, stroke_change
        for face in ("face-original", "face-edited"):
            snapshot(page, face, f"{face}-after")
        edited_face = changed_pixels(page, "face-edited-before", "face-edited-after")
        assert edited_face > 0, "the edited face did not follow the stroke"
        assert changed_pixels(page, "face-original-before", "face-original-after") == 0, "the original face changed"
        print(f"draw: {drawn_name} 120..150 set to {level[0]:.3f} cm; blendshapes Σ|Δ| = {stroke_change:.2f}; "
              f"edited face {edited_face} pixels changed")

        # A span of row 2 (Select, S): × scale, + offset, Smooth and Reset span apply to the
        # curve the span was selected on, inside the span only.
        page.key("s", "KeyS", 83)
        span_name = controls[2]
        page.drag(canvas_point(page, 30, 2), canvas_point(page, 50, 2), steps=5)
        assert page.eval(f"{E}.selection") == {"first": 30, "end": 51}, page.eval(f"{E}.selection")
        assert page.eval(f"{E}.active") == span_name
        inside = range(30, 51)

        def span_op(button, edits, what):
            prev = state()
            page.click(button)
            committed(edits, what)
            now = state()
            a, b = prev["controls"][span_name], now["controls"][span_name]
            assert a[:30] == b[:30] and a[51:] == b[51:], f"{what} changed frames outside the span"
            assert all(now["controls"][c] == prev["controls"][c] for c in controls if c != span_name), f"{what} changed another curve"
            change = total_change(prev["weights"], now["weights"])
            assert change > 1e-3, f"{what}: the blendshape curves did not change ({change})"
            return a, b, change

        page.eval("document.getElementById('scale-value').value = '1.5'")
        a, b, scale_change = span_op("span-scale", 2, "× scale")
        worst = max(abs(b[f] - 1.5 * a[f]) for f in inside)
        assert worst < 1e-5 * max(1, max(abs(v) for v in a)), f"× 1.5: off by {worst}"
        page.eval("document.getElementById('offset-value').value = '0.3'")
        a, b, offset_change = span_op("span-offset", 3, "+ offset")
        worst = max(abs(b[f] - a[f] - 0.3) for f in inside)
        assert worst < 1e-5, f"+ 0.3: off by {worst}"
        a, b, smooth_change = span_op("span-smooth", 4, "Smooth")
        # The offset left a step at each end of the span: smoothing lowers the curve's
        # roughness there (Σ of squared second differences over the span).
        rough = lambda v: sum((v[f - 1] - 2 * v[f] + v[f + 1]) ** 2 for f in inside)
        rough_before, rough_after = rough(a), rough(b)
        assert rough_after < 0.5 * rough_before, (rough_before, rough_after)
        a, b, reset_change = span_op("span-reset", 5, "Reset span")
        original_curve = page.eval(f"{E}.takes[0].original.controls['{span_name}']")
        worst = max(abs(b[f] - original_curve[f]) for f in inside)
        assert worst < 2e-6, f"Reset span: {worst} from the original"
        assert page.eval(f"{E}.takes[0].undo") == undo0 + 5
        print(f"span 30:51 of {span_name}: × 1.5, + 0.3 cm, Smooth (roughness {rough_before:.4f} → {rough_after:.4f}), Reset span; "
              f"blendshapes Σ|Δ| {scale_change:.2f}, {offset_change:.2f}, {smooth_change:.2f}, {reset_change:.2f}")
        # Five undos take the five edits back.
        for k in range(5):
            page.key("z", "KeyZ", 90, modifiers=2)
            page.wait(f"{E}.takes[0].undo === {undo0 + 4 - k}", "undo")
        assert state() == before, "undoing the tools' edits did not bring the take back"
        page.key("d", "KeyD", 68)

        if args.bench:
            # One mouse move at a time, each after the page has drawn the previous one's
            # answer: every sample is one edit's whole latency, not a queue behind other moves.
            page.key("d", "KeyD", 68)
            page.eval(f"{E}.stats.history = []")
            start, end = canvas_point(page, 150, 1), canvas_point(page, 150, 1, dy=-25)
            page.mouse("mousePressed", *start)
            for i in range(1, args.bench + 1):
                page.mouse("mouseMoved", start[0], start[1] + (end[1] - start[1]) * i / args.bench)
                page.wait(f"{E}.stats.history.length === {i} && !{E}.inflight", "a preview")
            page.mouse("mouseReleased", *end, buttons=0)
            page.wait(f"!{E}.inflight && !{E}.work", "the benchmark drag")
            h = page.eval(f"{E}.stats.history")
            for key in ("round_trip_ms", "server_ms", "model_ms", "redraw_ms", "total_ms"):
                v = sorted(s[key] for s in h)
                print(f"bench {key}: median {statistics.median(v):.1f}, p90 {v[int(0.9 * (len(v) - 1))]:.1f}, max {v[-1]:.1f} over {len(v)} edits")

        assert not page.exceptions, page.exceptions
        print("browser test passed")
    finally:
        if browser:
            browser.terminate()
            browser.wait(10)
        server.terminate()
        server.wait(10)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mograd", required=True)
    p.add_argument("--fixture", required=True)
    p.add_argument("--chromium", default="chromium")
    p.add_argument("--work", required=True)
    p.add_argument("--screenshot")
    p.add_argument("--bench", type=int, default=0)
    p.add_argument("--model", help="an editing model to use instead of the fixture's untrained one")
    args = p.parse_args()
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)
    work = os.path.realpath(args.work)
    subprocess.run([args.fixture, work, "202"], check=True)
    if args.model:
        shutil.copyfile(args.model, os.path.join(work, "model.h5"))
    profile = tempfile.mkdtemp(prefix="mograd_chromium_")
    try:
        run(args, work, profile)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
