"""A result's ``code_version`` names the code its worker loaded at start, not whatever the
checkout holds when the worker's first job arrives."""

import subprocess

from tests.conftest import ROOT


def test_a_worker_records_its_code_version_when_it_loads_its_kernels(monkeypatch, tmp_path):
    import core.warm_up
    from workers import celery_app, provenance

    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True).stdout.strip()
    monkeypatch.setattr(core.warm_up, "warm_up", lambda: None)
    provenance.code_version.cache_clear()
    try:
        celery_app._warm_up()
        # the checkout moves on (here: is gone) before the first job is claimed
        monkeypatch.setattr(provenance, "ROOT", tmp_path)
        assert provenance.code_version().startswith(head)
    finally:
        provenance.code_version.cache_clear()
