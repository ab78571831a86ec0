"""Headless Chromium (Debian's package, driven by Playwright) against a real local service."""

import copy
import shutil
from pathlib import Path

import pytest
from playwright.sync_api import expect, sync_playwright

from strider import Client
from strider.local import LocalService

REPO = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
TOKEN = "browser-test-token"

# CI machines can be slow and busy; assertions retry until these limits (ms).
expect.set_options(timeout=15_000)
PAGE_TIMEOUT_MS = 30_000

SPEC = {"kind": "dp", "model": {"name": "linear", "params": {"A": [[0, 1], [0, 0]], "B": [[0], [1]]}},
        "grid": {"lower": [-3, -3], "upper": [3, 3], "divisions": [41, 41]},
        "actions": {"lower": [-1], "upper": [1], "divisions": [3]},
        "cost": {"type": "min_time", "target": {"lower": [-0.2, -0.2], "upper": [0.2, 0.2]}},
        "dt": 0.05, "tolerance": 1e-5, "max_iterations": 5000}


@pytest.fixture
def spec():
    return copy.deepcopy(SPEC)


@pytest.fixture(scope="session")
def service():
    with LocalService(cwd=REPO) as svc:
        yield svc


@pytest.fixture(scope="session")
def token_service():
    with LocalService(cwd=REPO, token=TOKEN) as svc:
        yield svc


@pytest.fixture
def client(service):
    with Client(service.url, token="") as c:
        yield c


@pytest.fixture(scope="session")
def browser():
    if not shutil.which(CHROMIUM):
        pytest.fail(f"{CHROMIUM} is missing: apt-get install -y chromium")
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def page(browser):
    """A fresh context per test (own localStorage); page errors fail the test."""
    context = browser.new_context(viewport={"width": 1400, "height": 1100})
    page = context.new_page()
    page.set_default_timeout(PAGE_TIMEOUT_MS)
    errors = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    yield page
    context.close()
    assert not errors, f"JavaScript errors: {errors}"
