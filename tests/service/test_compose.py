"""docker-compose.yml is accepted by `docker compose config` and holds the services of a deployment."""

import shutil
import subprocess

import pytest
import yaml

from tests.conftest import ROOT


def compose_command() -> list[str]:
    if shutil.which("docker") is None:
        pytest.skip("no docker CLI on this machine")
    if subprocess.run(["docker", "compose", "version"], capture_output=True).returncode == 0:
        return ["docker", "compose"]
    if shutil.which("docker-compose"):
        return ["docker-compose"]
    pytest.fail("the docker CLI exists but neither `docker compose` nor `docker-compose` does "
                "(scripts/test.sh installs docker-compose)")


def test_compose_config_accepts_the_file():
    cmd = compose_command()
    out = subprocess.run([*cmd, "-f", str(ROOT / "docker-compose.yml"), "config"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    services = yaml.safe_load(out.stdout)["services"]
    assert {"api", "worker", "redis", "postgres"} <= set(services)
    env = services["worker"]["environment"]
    assert env["STRIDER_BROKER_URL"].startswith("redis://")
    assert env["STRIDER_DATABASE_URL"].startswith("postgresql")
    assert services["worker"]["deploy"]["replicas"] >= 1
    assert services["worker"]["restart"] == services["api"]["restart"] == "unless-stopped"
    assert "artifacts" in str(services["worker"]["volumes"]) and "artifacts" in str(services["api"]["volumes"])
