"""Open every notebook in JupyterLab in a real (headless) Chromium and check what a student sees.

    python tests/browser/run_in_browser.py                 # every notebook in notebooks/
    python tests/browser/run_in_browser.py notebooks/18.1-behavioral-cloning.ipynb

What ``make browser-test`` runs. It

1. copies the notebooks into a temporary folder (the browser runs and may save them there; the
   committed notebooks are never touched) and starts JupyterLab from this Python environment on
   127.0.0.1 and a free port, with a temporary configuration: a random token passed in the URL,
   no other address, no browser of its own, no update or news checks, no autosave, every cell
   in the page (no windowing), and empty user settings, workspaces, kernels and IPython profile;
2. drives Debian's Chromium (``--chromium``, default /usr/bin/chromium) through Playwright for
   Python (``executable_path``: no downloaded browser), refusing every request that is not for
   the JupyterLab server;
3. for each notebook: opens it, runs all cells (the Run menu), waits until every code cell has
   run, and checks that
   - no cell shows an error or anything on stderr, and no widget failed to display;
   - every interactive cell (one that calls ``interact`` or shows a widget, from the notebook's
     source and committed outputs) renders controls in the page: a slider, a dropdown or buttons;
   - moving one of its sliders (arrow keys on the handle), clicking one of its buttons or choosing
     another option of a dropdown changes what the cell shows: its figure (compared pixel by
     pixel), or its text where it shows no figure. Sliders are tried first, then plain buttons,
     then toggles and play controls, then dropdowns, up to six controls; a widget that records
     clicks, such as the labelling widget, must show the click;
4. saves a screenshot of each notebook (and of each interactive cell) in a temporary folder and
   prints where. Exit status 0 when every check passed.

Not collected by pytest: the file name matches neither ``test_*.py`` nor ``*_test.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote, urlparse

import nbformat
from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import sync_playwright

REPO = Path(__file__).resolve().parents[2]
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]

# A cell is interactive if it shows a widget in the page; it must, if its source calls interact
# or its committed output is a widget's text form (the notebooks keep only that text).
INTERACTIVE_SOURCE = re.compile(r"\binteract(ive|_manual)?\s*\(|@interact\b")
WIDGET_REPR = re.compile(
    r"^\s*(interactive|[A-Z]\w*(Box|Slider|Button|Buttons|Widget|Layout|Play|Dropdown))\("
)
WIDGET_VIEW = ".jp-Cell-outputArea .jupyter-widgets"  # a rendered ipywidgets view

# JupyterLab settings for the run: no news or update checks, no autosave, all cells in the DOM.
LAB_SETTINGS = {
    "@jupyterlab/apputils-extension/notification.jupyterlab-settings": {
        "fetchNews": "false",
        "checkForUpdates": False,
    },
    "@jupyterlab/docmanager-extension/plugin.jupyterlab-settings": {"autosave": False},
    "@jupyterlab/notebook-extension/tracker.jupyterlab-settings": {"windowingMode": "none"},
}

CONTROLS = (
    ".widget-slider, .jupyter-widget-slider, .noUi-target, button.jupyter-button, "
    ".widget-button, .widget-toggle-button, .widget-toggle-buttons button, .widget-dropdown select"
)

# Runs in the page: a summary of every code cell (prompt, whether its editor is empty, outputs).
CELLS_JS = """
() => Array.from(document.querySelectorAll('.jp-Notebook .jp-Cell')).map((cell, i) => {
  const code = cell.classList.contains('jp-CodeCell');
  const prompt = cell.querySelector('.jp-InputArea-prompt');
  const editor = cell.querySelector('.jp-InputArea-editor .cm-content');
  const outputs = cell.querySelector('.jp-OutputArea');
  const errors = Array.from(cell.querySelectorAll(
      '.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.stderr"]'))
      .map(e => e.innerText.slice(0, 400));
  const text = outputs ? outputs.innerText : '';
  const widgetFailures = (
      text.match(/Error displaying widget[^\\n]*|Error rendering[^\\n]*|Model not found[^\\n]*/g)
      || []);
  return {
    index: i,
    code: code,
    prompt: prompt ? prompt.innerText.trim() : '',
    empty: editor ? editor.innerText.trim().length === 0 : true,
    errors: errors,
    widgetFailures: widgetFailures,
  };
})
"""

# What one cell shows, as {images, text}: its pictures (img, canvas, svg) and its text outside
# the controls (a slider's readout changes when it moves; that does not count as a change).
SNAPSHOT_JS = """
(i) => {
  const cell = document.querySelectorAll('.jp-Notebook .jp-Cell')[i];
  const outs = Array.from(cell.querySelectorAll(
      '.jp-Cell-outputArea > .jp-OutputArea-child > .jp-OutputArea-output'));
  const pick = (sel) => outs.flatMap(o => Array.from(o.querySelectorAll(sel)));
  const hash = (str) => {  // FNV-1a: a short fingerprint of a long string
    let h = 2166136261;
    for (let k = 0; k < str.length; k++) { h ^= str.charCodeAt(k); h = Math.imul(h, 16777619); }
    return (h >>> 0).toString(16) + ':' + str.length;
  };
  // an image by its pixels (a widget's blob: URL changes on every update, even to the same picture)
  const pixels = (img) => {
    if (!img.complete || !img.naturalWidth) return 'loading:' + img.src.length;
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    c.getContext('2d').drawImage(img, 0, 0);
    return hash(c.toDataURL());
  };
  const imgs = pick('img').map(pixels);
  const canvases = pick('canvas').map(c => hash(c.toDataURL()));
  const svgs = pick('svg:not([data-icon])').filter(s => !s.closest('button'))
      .map(s => hash(s.outerHTML));
  const text = outs.map(o => {
    const copy = o.cloneNode(true);
    copy.querySelectorAll('.widget-readout, .widget-label, input, textarea, select, button, ' +
                          '.widget-slider, .noUi-target').forEach(e => e.remove());
    return copy.innerText;
  }).join('\\n');
  return {images: JSON.stringify([imgs, canvases, svgs]),
          hasImages: imgs.length + canvases.length + svgs.length > 0, text: text};
}
"""


@dataclass
class NotebookReport:
    name: str
    ok: bool = True
    problems: list[str] = field(default_factory=list)
    interactive: list[str] = field(default_factory=list)
    screenshots: list[Path] = field(default_factory=list)
    seconds: float = 0.0

    def fail(self, message: str) -> None:
        self.ok = False
        self.problems.append(message)


# ------------------------------------------------------------------------------ the server


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Lab:
    process: subprocess.Popen
    base: str
    token: str
    log: Path

    def api(self, method: str, path: str) -> object:
        req = urllib.request.Request(
            f"{self.base}{path}", method=method, headers={"Authorization": f"token {self.token}"}
        )
        with urllib.request.urlopen(req, timeout=10) as resp:
            body = resp.read()
        return json.loads(body) if body else None

    def shutdown_kernels(self) -> None:
        for session in self.api("GET", "/api/sessions") or []:
            self.api("DELETE", f"/api/sessions/{session['id']}")
        for kernel in self.api("GET", "/api/kernels") or []:
            self.api("DELETE", f"/api/kernels/{kernel['id']}")


def start_lab(root: Path, tmp: Path, python: str) -> Lab:
    """JupyterLab on 127.0.0.1 with a temporary configuration; waits until it answers."""
    port, token = free_port(), secrets.token_hex(24)
    dirs = {
        name: tmp / name
        for name in ("config", "data", "runtime", "settings", "workspaces", "ipython")
    }
    for d in dirs.values():
        d.mkdir(parents=True, exist_ok=True)
    server_config = {
        "ServerApp": {
            "ip": "127.0.0.1",
            "port": port,
            "port_retries": 0,
            "open_browser": False,
            "root_dir": str(root),
            "allow_remote_access": False,
            "allow_origin": "",
            "local_hostnames": ["localhost"],
            "allow_root": hasattr(os, "geteuid") and os.geteuid() == 0,  # containers run as root
            "terminals_enabled": False,
        },
        "IdentityProvider": {"token": token},
        # no update checks, and an extension manager that never asks PyPI
        "LabApp": {
            "check_for_updates_class": "jupyterlab.NeverCheckForUpdate",
            "extension_manager": "readonly",
        },
    }
    (dirs["config"] / "jupyter_server_config.json").write_text(json.dumps(server_config, indent=1))
    for rel, settings in LAB_SETTINGS.items():
        path = dirs["settings"] / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(settings))
    env = dict(os.environ)
    env.update(
        {
            "JUPYTER_CONFIG_DIR": str(dirs["config"]),
            "JUPYTER_DATA_DIR": str(dirs["data"]),
            "JUPYTER_RUNTIME_DIR": str(dirs["runtime"]),
            "JUPYTERLAB_SETTINGS_DIR": str(dirs["settings"]),
            "JUPYTERLAB_WORKSPACES_DIR": str(dirs["workspaces"]),
            "IPYTHONDIR": str(dirs["ipython"]),
            "JUPYTER_PLATFORM_DIRS": "1",
            "PYDEVD_DISABLE_FILE_VALIDATION": "1",
        }
    )
    env.pop("JUPYTER_PATH", None)
    log = tmp / "jupyterlab.log"
    cmd = [
        python,
        "-m",
        "jupyterlab",
        "--no-browser",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        f"--ServerApp.root_dir={root}",
        f"--IdentityProvider.token={token}",
    ]
    if server_config["ServerApp"]["allow_root"]:
        cmd.append("--allow-root")
    with open(log, "wb") as fh:
        process = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env, cwd=root)
    lab = Lab(process, f"http://127.0.0.1:{port}", token, log)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"JupyterLab exited with status {process.returncode}; see {log}")
        try:
            lab.api("GET", "/api/status")
            return lab
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            time.sleep(0.5)
    stop_lab(lab)
    raise RuntimeError(f"JupyterLab did not answer on {lab.base} within 90 s; see {log}")


def stop_lab(lab: Lab) -> None:
    if lab.process.poll() is None:
        lab.process.terminate()
        try:
            lab.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            lab.process.kill()
            lab.process.wait(timeout=10)


# ---------------------------------------------------------------------------- the notebooks


def expected_interactive_cells(path: Path) -> list[int]:
    """Indices (among all cells) of the cells that must show interactive controls."""
    nb = nbformat.read(path, as_version=4)
    found = []
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        by_source = bool(INTERACTIVE_SOURCE.search(cell.source))
        by_output = any(
            WIDGET_REPR.match(str(out.get("data", {}).get("text/plain", "")))
            for out in cell.get("outputs", [])
            if out.get("output_type") in ("display_data", "execute_result")
        )
        if by_source or by_output:
            found.append(i)
    return found


def cells_showing_widgets(page) -> list[int]:
    return page.evaluate(
        """(sel) => Array.from(document.querySelectorAll('.jp-Notebook .jp-Cell'))
             .map((cell, i) => cell.querySelector(sel) ? i : -1).filter(i => i >= 0)""",
        WIDGET_VIEW,
    )


def wait_for(predicate, timeout: float, interval: float = 0.25):
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(interval)


def run_all_cells(page) -> None:
    """Run > Run All Cells, through the menu as a person would."""
    page.locator(".lm-MenuBar-itemLabel", has_text=re.compile(r"^Run$")).first.click()
    page.locator(
        '.lm-Menu-item[data-command="runmenu:run-all"], '
        '.lm-Menu-item[data-command="notebook:run-all-cells"]'
    ).first.click()


def kernel_idle(page) -> bool:
    """The status bar says "<kernel> | Idle" (the toolbar's indicator is idle before a kernel)."""
    texts = page.evaluate(
        "() => Array.from(document.querySelectorAll('.jp-StatusBar-TextItem'))"
        ".map(e => e.innerText)"
    )
    return any(re.search(r"\S\s*\|\s*Idle\s*$", t or "") for t in texts)


def check_interaction(
    page, report: NotebookReport, cell: int, timeout: float, tries: int = 6
) -> None:
    """Move the cell's sliders or click its buttons, in page order, until what it shows changes.

    A cell with a picture must change its picture; a cell with only text, its text. Controls that
    change nothing by themselves (a toggle that selects what a later click will do, a button
    disabled because a run has ended) are passed over; up to ``tries`` controls are tried.
    """
    target = page.locator(".jp-Notebook .jp-Cell").nth(cell)
    outputs = target.locator(".jp-Cell-outputArea")
    sliders = outputs.locator(".noUi-handle:visible")
    # plain buttons first; toggles and play controls (which act on a later click or a timer) last
    enabled = ":is(button.jupyter-button, button.widget-button):not([disabled]):visible"
    plain = outputs.locator(f"{enabled}:not(.widget-toggle-button):not(.widget-play *)")
    others = outputs.locator(f"{enabled}:is(.widget-toggle-button, .widget-play *)")
    buttons = [plain.nth(i) for i in range(plain.count())] + [
        others.nth(i) for i in range(others.count())
    ]
    dropdowns = outputs.locator(".widget-dropdown select:not([disabled]):visible")
    n_sliders, n_buttons, n_dropdowns = sliders.count(), len(buttons), dropdowns.count()
    if n_sliders == 0 and n_buttons == 0 and n_dropdowns == 0:
        report.fail(
            f"cell {cell}: an interactive cell without a visible slider, dropdown or enabled button"
        )
        return
    target.scroll_into_view_if_needed()
    tried = []
    for kind, control in (
        [("slider", sliders.nth(i)) for i in range(n_sliders)]
        + [("button", b) for b in buttons]
        + [("dropdown", dropdowns.nth(i)) for i in range(n_dropdowns)]
    ):
        if len(tried) >= tries:
            break
        before = page.evaluate(SNAPSHOT_JS, cell)
        key = "images" if before["hasImages"] else "text"
        shown = "figure" if key == "images" else "text"

        def changed_now(key=key, before=before) -> bool:
            return page.evaluate(SNAPSHOT_JS, cell)[key] != before[key]

        wait = timeout if not tried else min(timeout, 5.0)
        if kind == "slider":
            what = f"moving slider {len([t for t in tried if t.startswith('slider')]) + 1}"
            control.focus(timeout=5000)
            for _ in range(2):
                control.press("ArrowRight", timeout=5000)
            changed = wait_for(changed_now, wait)
            if not changed:  # at the right end already: go left instead
                for _ in range(4):
                    control.press("ArrowLeft", timeout=5000)
                changed = wait_for(changed_now, wait)
        elif kind == "dropdown":
            n_options = control.locator("option").count()
            current = control.evaluate("e => e.selectedIndex")
            nth = len([t for t in tried if t.startswith("dropdown")]) + 1
            what = f"choosing option {(current + 1) % max(n_options, 1) + 1} of dropdown {nth}"
            control.select_option(index=(current + 1) % max(n_options, 1), timeout=5000)
            changed = wait_for(changed_now, wait)
        else:
            label = control.inner_text().strip() or control.get_attribute("title") or "?"
            what = f"clicking button {label!r}"
            control.click(timeout=5000)
            changed = wait_for(changed_now, wait)
        tried.append(f"{kind}: {what}")
        if changed:
            time.sleep(0.5)
            after = page.evaluate(SNAPSHOT_JS, cell)
            if key == "images" and after["text"] != before["text"]:
                shown += " and the text"  # e.g. a labelling widget's "State 2 of 12"
            report.interactive.append(f"cell {cell}: {what} changed the {shown}")
            return
    attempts = "; ".join(t.split(": ", 1)[1] for t in tried)
    report.fail(f"cell {cell}: nothing it shows changed after {attempts}")


def check_notebook(
    browser, lab: Lab, name: str, source: Path, shots: Path, timeout: float
) -> NotebookReport:
    report = NotebookReport(name)
    start = time.monotonic()
    expected = expected_interactive_cells(source)
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    refused: list[str] = []
    server = urlparse(lab.base).netloc

    def guard(route):
        if urlparse(route.request.url).netloc == server or route.request.url.startswith(
            ("data:", "blob:")
        ):
            route.continue_()
        else:
            refused.append(route.request.url)
            route.abort()

    context.route("**/*", guard)
    page = context.new_page()
    console_errors: list[str] = []
    page.on("pageerror", lambda exc: console_errors.append(str(exc)))
    try:
        page.goto(
            f"{lab.base}/lab/tree/{quote(name)}?reset&token={lab.token}",
            wait_until="domcontentloaded",
        )
        page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=60_000)
        if not wait_for(lambda: kernel_idle(page), 60):
            report.fail("the kernel did not become idle within 60 s of opening the notebook")
            return report
        dialog = page.locator(".jp-Dialog")
        if dialog.count():
            report.fail(f"a dialog asked something: {dialog.first.inner_text()[:200]!r}")
            return report
        run_all_cells(page)

        def finished():
            cells = page.evaluate(CELLS_JS)
            code = [c for c in cells if c["code"] and not c["empty"]]
            return (
                code
                and all(re.fullmatch(r"\[\d+\]:", c["prompt"]) for c in code)
                and kernel_idle(page)
            )

        if not wait_for(finished, timeout, interval=0.5):
            cells = page.evaluate(CELLS_JS)
            pending = [
                c["index"]
                for c in cells
                if c["code"] and not c["empty"] and not re.fullmatch(r"\[\d+\]:", c["prompt"])
            ]
            report.fail(
                f"not every cell ran within {timeout:.0f} s (still waiting: cells {pending})"
            )
        time.sleep(1.0)  # let the last widgets render
        cells = page.evaluate(CELLS_JS)
        for c in cells:
            for err in c["errors"]:
                report.fail(f"cell {c['index']} shows an error or stderr: {err[:300]!r}")
            for err in c["widgetFailures"]:
                report.fail(f"cell {c['index']}: {err[:200]}")
        n_cells = len(cells)
        nb_cells = len(nbformat.read(source, as_version=4).cells)
        if n_cells != nb_cells:
            report.fail(f"the page shows {n_cells} cells, the notebook has {nb_cells}")
        showing = cells_showing_widgets(page)
        for i in sorted(set(expected) | set(showing)):
            if i >= n_cells:
                continue
            controls = (
                page.locator(".jp-Notebook .jp-Cell")
                .nth(i)
                .locator(".jp-Cell-outputArea")
                .locator(CONTROLS)
            )
            if not wait_for(lambda controls=controls: controls.count() > 0, 30):
                why = (
                    "shows a widget"
                    if i in showing
                    else "should be interactive (it calls interact or showed a widget)"
                )
                report.fail(f"cell {i}: {why} but renders no slider, dropdown or button")
                continue
            try:
                check_interaction(page, report, i, timeout=30)
            except PlaywrightError as exc:
                report.fail(f"cell {i}: could not operate its controls: {str(exc).splitlines()[0]}")
            page.locator(".jp-Notebook .jp-Cell").nth(i).scroll_into_view_if_needed()
            shot = shots / f"{Path(name).stem}-cell{i:02d}.png"
            page.screenshot(path=str(shot))
            report.screenshots.append(shot)
        if not expected and not showing:
            report.interactive.append("no interactive cells")
        for err in console_errors:
            report.fail(f"JavaScript error in the page: {err[:300]}")
        if refused:
            report.fail(f"refused {len(refused)} request(s) to other addresses, e.g. {refused[0]}")
    finally:
        try:
            page.locator(".jp-Notebook .jp-Cell").first.scroll_into_view_if_needed(timeout=5000)
            shot = shots / f"{Path(name).stem}.png"
            page.screenshot(path=str(shot))
            report.screenshots.insert(0, shot)
        except Exception as exc:  # a screenshot is a courtesy; the checks above decide
            report.problems.append(f"(no screenshot: {exc})")
        context.close()
        try:
            lab.shutdown_kernels()
        except (urllib.error.URLError, OSError):
            pass
        report.seconds = time.monotonic() - start
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "notebooks", nargs="*", type=Path, help="notebooks to test (default: notebooks/*.ipynb)"
    )
    parser.add_argument(
        "--chromium", default="/usr/bin/chromium", help="the Chromium executable (Debian's package)"
    )
    parser.add_argument(
        "--timeout", type=float, default=300, help="seconds allowed for one notebook's cells"
    )
    parser.add_argument(
        "--keep", action="store_true", help="keep the temporary folder's server files too"
    )
    args = parser.parse_args(argv)

    chromium = Path(args.chromium)
    if not (chromium.is_file() and os.access(chromium, os.X_OK)):
        print(
            f"browser-test: no Chromium at {chromium} (Debian: apt-get install -y chromium)",
            file=sys.stderr,
        )
        return 2
    notebooks = [p.resolve() for p in args.notebooks] or sorted(
        (REPO / "notebooks").glob("*.ipynb")
    )
    if not notebooks:
        print("browser-test: no notebooks to test")
        return 0
    tmp = Path(tempfile.mkdtemp(prefix="chapter18-browser-"))
    shots = tmp / "screenshots"
    shots.mkdir()
    root = tmp / "notebooks"
    root.mkdir()
    for folder in sorted(
        {p.parent for p in notebooks}
    ):  # the notebooks and whatever sits beside them
        shutil.copytree(
            folder, root, dirs_exist_ok=True, ignore=shutil.ignore_patterns(".ipynb_checkpoints")
        )
    names = [p.name for p in notebooks]

    lab = start_lab(root, tmp / "server", sys.executable)
    reports: list[NotebookReport] = []
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(
                executable_path=str(chromium), headless=True, args=CHROMIUM_FLAGS
            )
            try:
                for name in names:
                    print(f"browser-test: {name} ...", flush=True)
                    report = check_notebook(browser, lab, name, root / name, shots, args.timeout)
                    reports.append(report)
                    status = "ok" if report.ok else "FAILED"
                    print(f"  {status} in {report.seconds:.1f} s", flush=True)
                    for line in report.interactive:
                        print(f"    {line}")
                    for line in report.problems:
                        print(f"    problem: {line}")
            finally:
                browser.close()
    finally:
        stop_lab(lab)
        if not args.keep:
            shutil.rmtree(tmp / "server", ignore_errors=True)
    failed = [r.name for r in reports if not r.ok]
    print(f"browser-test: screenshots in {shots}")
    if failed:
        print(f"browser-test: FAILED: {', '.join(failed)}")
        return 1
    print(f"browser-test: all {len(reports)} notebook(s) passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
