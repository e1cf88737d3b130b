"""Headless Chromium for the page tests: Debian's chromium and chromedriver, nothing downloaded."""

import os
import shutil
import tempfile

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--window-size=1280,1000")


def have_browser():
    return os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)


def new_browser():
    """A fresh headless Chromium (own profile); skip where the Debian packages are absent
    (tools/setup.sh installs them, so `make test` and CI have them)."""
    if not have_browser():
        pytest.skip("needs Debian's chromium and chromium-driver (tools/setup.sh installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="borfeo-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument("--user-data-dir=" + profile)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    original_quit = driver.quit

    def quit_and_clean():
        try:
            original_quit()
        finally:
            shutil.rmtree(profile, ignore_errors=True)

    driver.quit = quit_and_clean
    return driver


def wait_for(driver, condition, timeout=30.0, message=""):
    from selenium.webdriver.support.ui import WebDriverWait
    return WebDriverWait(driver, timeout, poll_frequency=0.05).until(lambda d: condition(d), message)


def text(driver, element_id):
    """An element's text as the page has it (hidden or not), stripped."""
    return driver.find_element("id", element_id).get_attribute("textContent").strip()


def shows(driver, element_id, check, timeout=60.0):
    """Wait until `check(the element's text)`; fail naming the text it has by then."""
    from selenium.common.exceptions import TimeoutException
    try:
        wait_for(driver, lambda d: check(text(d, element_id)), timeout)
    except TimeoutException:
        raise AssertionError("#%s did not match within %.0f s; it says %r"
                             % (element_id, timeout, text(driver, element_id))) from None


def decoded_qr(png):
    """The text of the QR code in a screenshot (PNG bytes), '' when none is read. OpenCV's
    classic detector misses about one code in 150 that a phone reads (it depends on the
    random token), so the ArUco-based detector gets a second look."""
    import cv2
    import numpy as np
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    for detector in (cv2.QRCodeDetector(), cv2.QRCodeDetectorAruco()):
        text_read = detector.detectAndDecode(image)[0]
        if text_read:
            return text_read
    return ""
