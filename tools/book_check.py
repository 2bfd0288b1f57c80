"""Open every page of the built course website in headless Chromium, as a reader would.

Usage: ``python tools/book_check.py [--student] [SITE]`` (``make book-check``
runs it on both editions; SITE defaults to ``.tmp/book/html``, what ``make
book`` builds).

The site is served on 127.0.0.1 from a thread; Debian's Chromium, driven by
Selenium through Debian's chromedriver (given by path, so Selenium Manager
never downloads a driver), opens every page and the check fails, with one line
per problem, on

* a JavaScript error: anything the console logs as an error, which includes
  uncaught exceptions and resources that fail to load (404s on the server
  are reported too);
* an image whose ``naturalWidth`` is 0 once the page has loaded;
* an image without alt text: no ``alt``, an empty one, or one that is only
  a file name (what docutils writes for an image that has none; the site's
  alt text comes from captions, ``book/alt_text.py``);
* content wider than the page, in a window :data:`WINDOW` wide: the page
  scrolls sideways (the document is wider than the window), or a block of
  the article (a paragraph's ``pre``, a table, an image, a cell's output,
  displayed maths) reaches past the article's right edge or scrolls
  sideways inside its own box (``scrollWidth > clientWidth``). A box that
  scrolls is not a fix: long lines wrap and tables wrap their cells
  (``book/_static/book.css``);
* a link to a page, anchor or file of the site that does not exist;
* an equation MathJax did not typeset: a ``math`` element without MathJax's
  output, a MathJax error, or text outside code that still reads ``$…$``,
  ``$$…$$``, ``\\(…\\)`` or ``\\[…\\]``;
* a request to anywhere but the local server (the pages must work offline;
  Chromium is told to resolve no other host, so such a request also fails);
* with ``--student`` (the student edition, ``make book-student``): a worked
  solution in the site (a page, a source or a download under a
  ``solutions`` folder or named ``*-solutions.*``, or an entry in the search
  index) or a link to one.

It saves screenshots of the front page and of the first chapter next to SITE
(``.tmp/book/front-page.png``, ``.tmp/book/chapter.png``).
"""
import argparse
import functools
import http.server
import os
import re
import shutil
import sys
import tempfile
import threading
from pathlib import Path
from urllib.parse import unquote, urlsplit

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
CHROMEDRIVER = "chromedriver"
INSTALL_HINT = (
    "book-check needs Debian's Chromium and its driver: "
    "sudo apt-get install chromium chromium-driver"
)
# The window the pages are laid out in (a laptop's browser, maximised).
WINDOW = (1400, 1000)
# Without these a headless Chromium on a machine with no network waits on
# connections (sync, updates, QUIC probes) it will never get.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    f"--window-size={WINDOW[0]},{WINDOW[1]}",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
]
SCREENSHOT_HEIGHT = 2400
PAGE_TIMEOUT = 60

# Run in the page once it has loaded: waits for every image and for MathJax,
# then returns what the checks need. Text inside code and MathJax's own output
# is not prose, so a `$` there is not an equation.
INSPECT_JS = r"""
const done = arguments[arguments.length - 1];
window.bookCheckInspected = true;
const images = Array.from(document.images);
images.forEach(img => { img.loading = "eager"; });
const settled = images.map(img => img.complete ? Promise.resolve()
    : new Promise(resolve => { img.onload = img.onerror = resolve; }));
const typeset = (window.MathJax && MathJax.startup && MathJax.startup.promise)
    ? MathJax.startup.promise : Promise.resolve();
let timedOut = false;
const timeout = new Promise(resolve => setTimeout(() => { timedOut = true; resolve(); }, 15000));
Promise.race([Promise.all([...settled, typeset]), timeout]).then(() => {
  const skip = "pre, code, script, style, textarea, mjx-container, .highlight";
  const raw = [];
  const pattern = /\$\$[^$]+?\$\$|\$(?=\S)[^$\n]*?\S\$|\\\([\s\S]+?\\\)|\\\[[\s\S]+?\\\]/g;
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    if (node.parentElement.closest(skip)) continue;
    for (const match of node.textContent.matchAll(pattern)) raw.push(match[0].slice(0, 80));
  }
  const math = Array.from(document.querySelectorAll(".math"));
  const article = document.querySelector(".bd-article") || document.querySelector("main") || document.body;
  const edge = article.getBoundingClientRect().right;
  const blocks = "pre, table, img, .cell_output > *, mjx-container[display], .pst-scrollable-table-container, "
               + "div.highlight, .output, blockquote, dl, ul, ol, p";
  const describe = el => {
    const what = el.tagName.toLowerCase() + (el.className && typeof el.className === "string"
                 ? "." + el.className.trim().split(/\s+/).slice(0, 2).join(".") : "");
    return what + ": " + (el.innerText || el.getAttribute("src") || "").trim().replace(/\s+/g, " ").slice(0, 60);
  };
  const wide = [];
  for (const el of article.querySelectorAll(blocks)) {
    const box = el.getBoundingClientRect();
    if (box.width === 0 || el.closest("details:not([open])")) continue;
    const past = Math.round(box.right - edge);
    const inner = el.scrollWidth - el.clientWidth;
    if (past > 1) wide.push(`${describe(el)} (${past} px past the article's edge)`);
    else if (el.clientWidth > 0 && inner > 1 && getComputedStyle(el).overflowX !== "visible")
      wide.push(`${describe(el)} (scrolls sideways by ${inner} px)`);
  }
  done({
    timedOut: timedOut,
    images: images.map(img => ({src: img.currentSrc || img.src, width: img.naturalWidth,
                                alt: img.getAttribute("alt")})),
    pageWidth: document.documentElement.scrollWidth,
    windowWidth: document.documentElement.clientWidth,
    wide: wide,
    math: math.length,
    untypeset: math.filter(el => !el.querySelector("mjx-container"))
                   .map(el => el.textContent.trim().slice(0, 80)),
    mathErrors: Array.from(document.querySelectorAll("mjx-merror"))
                   .map(el => el.textContent.trim().slice(0, 80)),
    raw: raw,
    links: Array.from(document.querySelectorAll("a[href]")).map(a => a.href),
    ids: Array.from(document.querySelectorAll("[id], a[name]")).map(el => el.id || el.name),
    resources: performance.getEntriesByType("resource").map(e => e.name),
  });
});
"""


class Server(http.server.ThreadingHTTPServer):
    """Serves SITE on a free port of 127.0.0.1 and remembers failed requests."""

    def __init__(self, site):
        self.failed = []
        server = self

        class Handler(http.server.SimpleHTTPRequestHandler):
            def log_request(self, code="-", size="-"):
                if str(code).isdigit() and int(code) >= 400:
                    server.failed.append(f"{code} {self.path}")

            def log_message(self, format, *args):
                pass

        super().__init__(("127.0.0.1", 0), functools.partial(Handler, directory=str(site)))
        self.origin = f"http://127.0.0.1:{self.server_address[1]}"


def find_browser():
    chromium = next(filter(None, map(shutil.which, CHROMIUM_NAMES)), None)
    driver = shutil.which(CHROMEDRIVER)
    if chromium is None or driver is None:
        missing = " and ".join(
            name for name, path in (("Chromium", chromium), ("chromedriver", driver)) if path is None
        )
        sys.exit(f"book-check: {missing} not found. {INSTALL_HINT}")
    return chromium, driver


def start_browser(chromium, driver, profile):
    os.environ["SE_OFFLINE"] = "true"  # never let Selenium Manager reach out
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS + [f"--user-data-dir={profile}"]:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    browser = webdriver.Chrome(options=options, service=Service(executable_path=driver))
    browser.set_page_load_timeout(PAGE_TIMEOUT)
    browser.set_script_timeout(PAGE_TIMEOUT)
    return browser


def open_page(browser, url):
    """Navigate to url and wait until its own document has loaded.

    chromedriver's `get` sometimes returns while the previous document is still
    the current one, so wait for a document that INSPECT_JS has not marked yet.
    """
    from selenium.common.exceptions import JavascriptException
    from selenium.webdriver.support.ui import WebDriverWait

    browser.get(url)
    WebDriverWait(browser, PAGE_TIMEOUT, ignored_exceptions=[JavascriptException]).until(
        lambda b: b.execute_script(
            "return !window.bookCheckInspected && document.readyState === 'complete'"
            " && location.href === arguments[0]", url)
    )


def screenshot(browser, path):
    """A PNG of the top of the page, at least SCREENSHOT_HEIGHT pixels and down to its first figure.

    The window is made that tall for the shot, so the page is laid out as a
    reader with a tall screen would see it, then set back.
    """
    height = browser.execute_script(
        "const figure = document.querySelector('.cell_output img');"
        "const bottom = figure ? figure.getBoundingClientRect().bottom + window.scrollY + 40 : 0;"
        f"return Math.min(document.documentElement.scrollHeight, Math.max({SCREENSHOT_HEIGHT}, bottom));"
    )
    size = browser.get_window_size()
    frame = browser.execute_script("return window.outerHeight - window.innerHeight")
    browser.set_window_size(size["width"], height + frame)
    browser.execute_async_script(
        "const done = arguments[0];"
        "requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(done, 200)));"
    )
    browser.save_screenshot(path)
    browser.set_window_size(size["width"], size["height"])


def local_file(site, url):
    """The file of SITE that a URL on the local server names, and its fragment."""
    parts = urlsplit(url)
    path = site / unquote(parts.path).lstrip("/")
    if path.is_dir():
        path = path / "index.html"
    return path, unquote(parts.fragment)


def has_alt_text(alt, src):
    """Whether an image's alt text says something: not missing, not blank, not just a file name."""
    alt = (alt or "").strip()
    if not alt:
        return False
    name = unquote(urlsplit(src).path).rsplit("/", 1)[-1]
    return alt.rsplit("/", 1)[-1] != name and not re.fullmatch(r"\S+\.(png|jpe?g|gif|svg|webp)", alt, re.I)


def is_solution(path):
    """Whether a path or URL path of the site names a worked solution (notebooks/solutions/, *-solutions.*)."""
    parts = unquote(path).strip("/").split("/")
    return "solutions" in parts[:-1] or parts[-1].split(".")[0].endswith("-solutions")


def solutions_left_in(site):
    """The student edition's files that are, or list, a worked solution."""
    found = [f"solution in the student edition: {p.relative_to(site).as_posix()}"
             for p in sorted(site.rglob("*")) if is_solution(p.relative_to(site).as_posix())]
    index = site / "searchindex.js"
    if index.is_file() and "notebooks/solutions" in index.read_text():
        found.append("solution in the student edition: searchindex.js lists one")
    return found


def check(site, browser, server, student=False):
    from selenium.common.exceptions import TimeoutException

    pages = sorted(
        p for p in site.rglob("*.html")
        if not any(part.startswith("_") for part in p.relative_to(site).parts)
    )
    pages.sort(key=lambda p: p != site / "index.html")  # the front page first
    chapter = next((p for p in pages if p.parent.name == "notebooks"), None)
    problems, ids, links, all_links = [], {}, [], []
    counts = {"pages": len(pages), "images": 0, "equations": 0}
    for page in pages:
        name = page.relative_to(site).as_posix()
        try:
            open_page(browser, f"{server.origin}/{name}")
            found = browser.execute_async_script(INSPECT_JS)
        except TimeoutException:
            problems.append(f"{name}: did not load in {PAGE_TIMEOUT} s")
            continue
        if found["timedOut"]:
            problems.append(f"{name}: images or MathJax still loading after 15 s")
        for entry in browser.get_log("browser"):
            if entry["level"] == "SEVERE":
                problems.append(f"{name}: console error: {entry['message']}")
        for image in found["images"]:
            if image["width"] == 0:
                problems.append(f"{name}: image does not load: {image['src']}")
            if not has_alt_text(image["alt"], image["src"]):
                problems.append(f"{name}: image without alt text: {image['src']}")
        if found["pageWidth"] > found["windowWidth"]:
            problems.append(f"{name}: the page scrolls sideways ({found['pageWidth']} px wide in a "
                            f"{found['windowWidth']} px window)")
        problems += [f"{name}: wider than the page: {block}" for block in found["wide"]]
        counts["images"] += len(found["images"])
        counts["equations"] += found["math"]
        problems += [f"{name}: equation not typeset: {text}" for text in found["untypeset"]]
        problems += [f"{name}: MathJax error: {text}" for text in found["mathErrors"]]
        problems += [f"{name}: raw equation in the text: {text}" for text in found["raw"]]
        outside = [u for u in found["resources"] if not u.startswith((server.origin, "data:", "blob:"))]
        problems += [f"{name}: loads a resource from outside the site: {url}" for url in outside]
        ids[page] = set(found["ids"])
        links += [(name, url) for url in found["links"] if url.startswith(server.origin)]
        all_links += [(name, url) for url in found["links"]]
        if page == site / "index.html":
            screenshot(browser, site.parent / "front-page.png")
        elif page == chapter:
            screenshot(browser, site.parent / "chapter.png")

    if student:
        problems += solutions_left_in(site)
        problems += [f"{name}: link to a solution in the student edition: {url.removeprefix(server.origin)}"
                     for name, url in sorted(set(all_links)) if is_solution(urlsplit(url).path)]
    for name, url in sorted(set(links)):
        target, fragment = local_file(site, url)
        if not target.is_file():
            problems.append(f"{name}: broken link to {url.removeprefix(server.origin)}")
        elif fragment and target.suffix == ".html" and fragment not in ids.get(target, ()):
            problems.append(f"{name}: link to a missing anchor: {url.removeprefix(server.origin)}")
    counts["links"] = len(links)
    counts["distinct links"] = len(set(url for _, url in links))
    problems += [f"server: {failure}" for failure in server.failed]
    return problems, counts


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("site", nargs="?", type=Path, default=ROOT / ".tmp" / "book" / "html")
    parser.add_argument("--student", action="store_true",
                        help="the student edition: also fail on a worked solution or a link to one")
    args = parser.parse_args()
    site = args.site.resolve()
    chromium, driver = find_browser()
    if not (site / "index.html").is_file():
        sys.exit(f"book-check: {site}/index.html not found: run `make book` first")

    server = Server(site)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    with tempfile.TemporaryDirectory() as profile:
        browser = start_browser(chromium, driver, profile)
        try:
            problems, counts = check(site, browser, server, student=args.student)
        finally:
            browser.quit()
            server.shutdown()

    summary = ", ".join(f"{n} {what}" for what, n in counts.items())
    for problem in problems:
        print(f"book-check: {problem}")
    edition = " (student edition: no solutions)" if args.student else ""
    print(f"book-check: {summary}{edition}; screenshots in {site.parent}")
    if problems:
        sys.exit(f"book-check: {len(problems)} problem(s)")
    print("book-check: every page passed")


if __name__ == "__main__":
    main()
