"""Shared by the web rostests: the console's URL, a browser on it, the page's text."""

import json
import os
import sys
import time
import urllib.error
import urllib.request

import rospy

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "unit"))
from web_browser import decoded_qr, new_browser, shows, text, wait_for  # noqa: E402  (test/unit/web_browser.py)

__all__ = ["call_json", "console_url", "decoded_qr", "open_page", "rate_on_page", "screenshots_dir", "shows", "text",
           "wait_for"]


def console_url(path="/", timeout=60.0, token=None, node="/web_node"):
    """The URL of web_node (`node`: its name) once it listens (it is started on port 0 and
    says where); with `token`, the URL a browser opens first behind it."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        port = rospy.get_param(node + "/bound_port", None)
        if port:
            return "http://127.0.0.1:%d%s%s" % (port, path, "?token=" + token if token else "")
        time.sleep(0.2)
    raise AssertionError("%s did not report its port within %.0f s" % (node, timeout))


def call_json(path, body=None, node="/web_node"):
    """(status, the JSON reply) of GET `path` (body None) or POST `body` to the console's API."""
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(console_url(path, node=node), data=data,
                                     headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def open_page(path="/", token=None):
    browser = new_browser()
    browser.get(console_url(path, token=token))
    wait_for(browser, lambda d: text(d, "conn") == "live", message="the event stream did not connect")
    return browser


def screenshots_dir():
    """<the test's ~runs_root>/screenshots: what the pages showed, kept for a look (docs/images)."""
    path = os.path.join(rospy.get_param("~runs_root"), "screenshots")
    os.makedirs(path, exist_ok=True)
    return path


def rate_on_page(tablet, trial, emotion, value):
    """A person's rating on /rate: once the trial's form shows, a tap on the number, then send
    (a busy machine may paint the countdown before the form takes taps)."""
    wait_for(tablet, lambda d: d.find_element("id", "rating-form").is_displayed()
             and text(d, "trial-title") == "Trial %d" % trial, message=text(tablet, "trial-title"))
    number = tablet.find_element("id", "rate-%s-%d" % (emotion, value)).find_element("xpath", "..")
    wait_for(tablet, lambda d: number.is_displayed() and number.is_enabled(), message="the number takes no tap")
    number.click()
    tablet.find_element("id", "submit-rating").click()
