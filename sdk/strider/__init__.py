"""Python client for the Strider service: ``Client(url).submit(spec).wait()``."""

from strider.client import Client
from strider.errors import JobFailed, StriderError, WaitTimeout
from strider.job import Artifact, Job

__all__ = ["Artifact", "Client", "Job", "JobFailed", "StriderError", "WaitTimeout"]
