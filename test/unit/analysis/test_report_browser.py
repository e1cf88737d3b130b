"""A run report in real headless Chromium: face crops shown at their size, a click opens the full frame
over the page and a click closes it; the index links every run's report.

`.venv/bin/python test/unit/analysis/test_report_browser.py docs/images` writes the screenshots of docs/report.md.
"""

import os
import sys

import pytest

from borfeo_ros.analysis.reports import report as R
from borfeo_ros.analysis.reports.report_faces import CROP_SIZE
from synthetic_runs import write_synthetic_run
from web_browser import new_browser, wait_for

SHOTS = ("report_summary.png", "report_gallery.png", "report_frame.png", "report_model.png", "report_index.png")


def write_demo_report(root):
    """Two earlier runs (one with its report) and a happiness run on the simulated face with a confirm
    phase whose best is below the observed peak; returns the happiness run's ReportResult."""
    earlier = write_synthetic_run(root, "sadness", n_trials=30, n_initial=8, seed=1, stamp="20261213-101500",
                                  outcome="done")
    write_synthetic_run(root, "fear", n_trials=6, n_initial=3, seed=2, stamp="20261212-170000", outcome="failed")
    R.write_report([earlier], with_model=False)
    run = write_synthetic_run(root, "happiness", n_trials=24, n_initial=6, confirm=6, confirm_top=3, seed=3,
                              faces=True, stamp="20261214-093000", outcome="done")
    return run, R.write_report([run], n_points=8, n_samples=30)


def by_css(driver, css):
    from selenium.webdriver.common.by import By
    return driver.find_elements(By.CSS_SELECTOR, css)


def show(driver, css):
    """Scroll so the element is at the top of the window."""
    driver.execute_script("arguments[0].scrollIntoView(true);", by_css(driver, css)[0])


def screenshots(out_dir, work_dir):
    """Drive the report of runs written into work_dir as a reader would, checking each step; returns
    {file name: path} of SHOTS in out_dir."""
    run, res = write_demo_report(work_dir)
    page = res.run_pages[os.path.normpath(run)]
    shots = {name: os.path.join(out_dir, name) for name in SHOTS}
    d = new_browser()
    try:
        d.set_window_size(1280, 1000)          # the summary and the whole convergence figure
        d.get("file://" + page)
        wait_for(d, lambda d: d.execute_script("return document.readyState") == "complete")
        d.save_screenshot(shots["report_summary.png"])
        d.set_window_size(1280, 900)

        faces = by_css(d, "img.face")
        assert len(faces) == 6                                   # the prototype and the 5 best
        for img in faces:
            size = d.execute_script("var r = arguments[0].getBoundingClientRect(); "
                                    "return [arguments[0].naturalWidth, r.width, r.height];", img)
            assert size == [CROP_SIZE, CROP_SIZE, CROP_SIZE], size     # shown at the crop's own size
        boxes = by_css(d, ".lightbox")
        assert boxes and not any(b.is_displayed() for b in boxes)
        show(d, "#gallery")
        d.execute_script("window.scrollBy(0, -40);")
        d.save_screenshot(shots["report_gallery.png"])

        faces[1].click()                                         # the best expression
        wait_for(d, lambda d: by_css(d, ".lightbox:target") and by_css(d, ".lightbox:target")[0].is_displayed(),
                 message="the full frame opens")
        frame = by_css(d, ".lightbox:target img.frame")[0]
        natural, shown = d.execute_script("return [arguments[0].naturalWidth, "
                                          "arguments[0].getBoundingClientRect().width];", frame)
        assert natural == 640 and shown == 640                   # the whole camera frame, at full size
        assert frame.get_attribute("alt") == faces[1].get_attribute("alt") + ", full frame"
        d.save_screenshot(shots["report_frame.png"])
        by_css(d, ".lightbox:target figcaption a")[0].click()    # close
        wait_for(d, lambda d: not any(b.is_displayed() for b in by_css(d, ".lightbox")), message="closed")

        d.set_window_size(1280, 1350)          # the whole figure and the top of its table
        show(d, "img[alt='partial dependence']")
        d.save_screenshot(shots["report_model.png"])
        d.set_window_size(1280, 900)

        by_css(d, "a[href='index.html']")[0].click()
        wait_for(d, lambda d: d.title == "borfeo runs")
        rows = [r.text for r in by_css(d, "tr")][1:]
        assert [r.split()[0] for r in rows] == ["happiness_20261214-093000", "sadness_20261213-101500",
                                                "fear_20261212-170000"]
        d.save_screenshot(shots["report_index.png"])
        by_css(d, "a[href$='sadness_20261213-101500.html']")[0].click()   # another run's own report
        wait_for(d, lambda d: d.title == "borfeo run sadness_20261213-101500", message="the other run's report")
    finally:
        d.quit()
    return shots


@pytest.mark.slow
def test_a_reader_opens_a_face_and_another_runs_report(tmp_path):
    shots = screenshots(str(tmp_path), str(tmp_path / "runs"))
    assert all(os.path.getsize(p) > 10000 for p in shots.values())


if __name__ == "__main__":
    import shutil
    import tempfile
    work = tempfile.mkdtemp(prefix="borfeo-report-")
    try:
        for path in screenshots(sys.argv[1], work).values():
            print(path)
    finally:
        shutil.rmtree(work)
