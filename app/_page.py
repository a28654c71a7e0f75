"""What a person does on the app's page, in Playwright terms (shared by the browser tests, the benchmark, screenshots).

Selectors as checked on this machine: a slider's label has ``for=UUID``, its Mantine root ``id=UUID``,
the thumb is ``[role=slider]`` with ``aria-valuenow``, its number box the ``input`` beside it.
"""

from __future__ import annotations

import time
from typing import Any

__all__ = ["commit_latencies", "commit_latency", "number_box", "slider_id", "thumb_value", "type_into", "wait_text"]


def slider_id(page: Any, label: str) -> str:
    """The UUID of the slider labelled ``label``."""
    uuid = page.locator("label", has_text=label).first.get_attribute("for")
    if not uuid:
        raise LookupError(f"no slider labelled {label!r} on the page")
    return str(uuid)


def number_box(page: Any, label: str) -> Any:
    """The number box beside slider ``label``."""
    return page.locator(f'[id="{slider_id(page, label)}"] ~ div input.mantine-NumberInput-input')


def thumb_value(page: Any, label: str) -> float:
    """The value the slider's thumb shows (``aria-valuenow``)."""
    return float(page.locator(f'[id="{slider_id(page, label)}"] [role="slider"]').get_attribute("aria-valuenow"))


def type_into(page: Any, label: str, text: str, delay_ms: float = 120.0, enter: bool = True) -> None:
    """Select the box's text and type ``text`` key by key (``delay_ms`` apart), then Enter (a person's pace).

    A person's Enter comes a moment after the last key: the 150 ms before it also keep clear of viser's
    50 ms message throttle, which keeps only the newest of two messages sent within 50 ms (a busy page runs
    the throttle's timer late, after the key events).
    """
    box = number_box(page, label)
    box.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(text, delay=delay_ms)
    if enter:
        time.sleep(0.15)
        page.keyboard.press("Enter")


def wait_text(page: Any, text: str, timeout_ms: float = 10_000) -> None:
    """Wait until ``text`` is in the page's visible text."""
    page.wait_for_function("(t) => document.body.innerText.includes(t)", arg=text, timeout=timeout_ms, polling="raf")


#: Installed before a change: resolves with the times [ms] from the next Enter keydown to ``text`` in a table cell
#: (the derived values), and to that with the status line reporting the full check (not a preview); -1 for what did
#: not come within 15 s of Enter, [-2, -2] when no Enter comes within 120 s.
_COMMIT_LATENCY_JS = """([text]) => { window.__hopLatency = new Promise((resolve) => {
  let start = null, shown = null;
  const onKey = (e) => {
    if (e.key !== "Enter" || start !== null) return;
    start = performance.now();
    // counted from Enter: reaching the box may take long on a busy page
    setTimeout(() => done([shown === null ? -1 : shown, -1]), 15000);
  };
  document.addEventListener("keydown", onKey, {capture: true});
  const seen = () => [...document.querySelectorAll("td")].some((td) => td.textContent.trim() === text);
  const full = () => {
    const line = document.querySelector(".hop-status-line");
    return line !== null && line.textContent.includes("(full check at ") && !document.body.innerText.includes("(preview)");
  };
  const done = (result) => {
    observer.disconnect(); document.removeEventListener("keydown", onKey, {capture: true}); resolve(result);
  };
  const observer = new MutationObserver(() => {
    if (start === null || !seen()) return;
    const now = performance.now();
    if (shown === null) shown = now - start;
    if (full()) done([shown, now - start]);
  });
  observer.observe(document.body, {subtree: true, childList: true, characterData: true});
  setTimeout(() => { if (start === null) done([-2, -2]); }, 120000);  // no Enter at all
}); }"""


#: The pause between keys of :func:`commit_latencies` [ms].
TYPING_DELAY_MS = 30


def commit_latencies(page: Any, label: str, value: str, cell_text: str) -> tuple[float, float]:
    """Type ``value`` into slider ``label``'s box, press Enter; return the times [ms] until it shows, and its verdict.

    Measured in the page from the Enter keydown: until ``cell_text`` is in a table cell (the derived values
    table, drawn in the same update as the status), and until then with the status line reporting the
    full check at the full rate (the design's verdict; the same time when no preview comes first).
    """
    page.evaluate(_COMMIT_LATENCY_JS, [cell_text])
    box = number_box(page, label)
    box.click()
    page.keyboard.press("Control+A")
    # A fast typist's 30 ms a key: typed with no pause at all, viser's number box lost the last key now and then
    # ("0.362" read "0.36" in 1 of 4-5 runs, the box's text at Enter), which no person types.
    page.keyboard.type(value, delay=TYPING_DELAY_MS)
    time.sleep(0.15)
    page.keyboard.press("Enter")
    shown, verdict = (float(x) for x in page.evaluate("() => window.__hopLatency"))
    if shown == -2:
        raise TimeoutError(f"no Enter reached the page within 120 s of starting to type into {label}'s box")
    if shown < 0 or verdict < 0:
        status = page.evaluate("() => document.querySelector('.hop-status-line')?.textContent ?? '(no status line)'")
        raise TimeoutError(
            f"{'the full check' if shown >= 0 else repr(cell_text) + ' and the full check'} did not show within 15 s"
            f" of Enter in {label}'s box"
            f" (the box holds {box.input_value()!r}, the status line reads {status!r})"
        )
    return shown, verdict


def commit_latency(page: Any, label: str, value: str, cell_text: str) -> float:
    """The time [ms] from Enter in slider ``label``'s box to the new value and the full check's status on the page."""
    return commit_latencies(page, label, value, cell_text)[1]
