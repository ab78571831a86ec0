"""Headless Chromium (Debian's package, driven by Playwright) against a real local service."""

import copy
import shutil

import pytest
from playwright.sync_api import expect, sync_playwright

from strider import Client
from tests.conftest import LINEAR_MIN_TIME as SPEC  # 41×41 double integrator: well under a second

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]

# CI machines can be slow and busy; assertions retry until these limits (ms).
expect.set_options(timeout=15_000)
PAGE_TIMEOUT_MS = 30_000

@pytest.fixture
def spec():
    return copy.deepcopy(SPEC)


@pytest.fixture(scope="session")
def service(local_service):
    return local_service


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
