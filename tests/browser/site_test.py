"""`make site-test`: open every page of the static edition in headless Chromium, offline.

Every request that would leave the machine is blocked (and counted as a failure): the site must be
complete offline. For each page: no request fails, every image has loaded (natural width > 0),
and, where the page holds math, MathJax has typeset it without errors. Prints one line per page
and exits 1 if any page fails.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "build" / "site"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from run_in_browser import CHROMIUM_FLAGS  # noqa: E402

CHECK = """() => ({
  images: Array.from(document.images)
      .map(i => [i.getAttribute('src'), i.complete && i.naturalWidth > 0]),
  math: document.querySelectorAll('mjx-container').length,
  mathErrors: document.querySelectorAll('mjx-merror').length,
  rawMath: document.querySelectorAll('.math, span.math, div.math').length,
})"""


def check_page(page, path: Path) -> list[str]:
    failed: list[str] = []
    page.on("requestfailed", lambda r: failed.append(f"request failed: {r.url} ({r.failure})"))
    page.goto(path.as_uri(), wait_until="load")
    page.wait_for_function(
        "() => !window.MathJax || (window.MathJax.startup && window.MathJax.startup.promise)"
    )
    page.evaluate(
        "() => window.MathJax && window.MathJax.startup ? window.MathJax.startup.promise : null"
    )
    info = page.evaluate(CHECK)
    problems = list(failed)
    problems += [f"image did not load: {src}" for src, ok in info["images"] if not ok]
    if info["rawMath"] and not info["math"]:
        problems.append(f"{info['rawMath']} math elements but nothing typeset")
    if info["mathErrors"]:
        problems.append(f"{info['mathErrors']} MathJax errors")
    return problems, info


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args(argv)
    pages = [SITE / "index.html", *sorted((SITE / "notebooks").glob("*.html"))]
    if not pages[0].is_file():
        print("site-test: build/site/index.html is missing: run `make site` first", file=sys.stderr)
        return 1
    from playwright.sync_api import sync_playwright

    bad = 0
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=args.chromium, headless=True, args=CHROMIUM_FLAGS
        )
        context = browser.new_context()
        blocked: list[str] = []

        def route(r):
            if r.request.url.startswith("file://"):
                return r.continue_()
            blocked.append(r.request.url)
            return r.abort()

        context.route("**/*", route)
        for path in pages:
            page = context.new_page()
            before = len(blocked)
            problems, info = check_page(page, path)
            problems += [f"blocked off-machine request: {u}" for u in blocked[before:]]
            page.close()
            rel = path.relative_to(SITE)
            status = "ok" if not problems else "FAILED"
            print(
                f"{status:6s} {rel}: {len(info['images'])} images, {info['math']} typeset formulas"
            )
            for p in problems[:10]:
                print(f"         {p}")
            bad += bool(problems)
        browser.close()
    print(f"site-test: {len(pages) - bad} of {len(pages)} pages passed")
    return int(bad > 0)


if __name__ == "__main__":
    sys.exit(main())
