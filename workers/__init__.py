"""Celery workers: turn a stored job spec into a core call and record what comes out."""
